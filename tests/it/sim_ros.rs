//! ROS map_server maps: PGM P2 and P5, negate, both thresholds, merged boxes, side file.

use gpc::sim::{load_ros_map, Map, Pose, RosStartGoal};
use std::path::Path;

fn write(dir: &Path, name: &str, bytes: &[u8]) {
    std::fs::write(dir.join(name), bytes).unwrap();
}

// 6x4 image, 0.5 m cells. Values: 0 = black (occupied), 255 = white (free), 128 = grey.
const PIX: [u8; 24] = [
    0, 0, 255, 255, 255, 255, //
    0, 0, 255, 255, 128, 255, //
    255, 255, 255, 255, 255, 255, //
    255, 255, 255, 255, 255, 0,
];

fn p2() -> Vec<u8> {
    let mut s = String::from("P2\n# test\n6 4\n255\n");
    for v in PIX {
        s.push_str(&format!("{v} "));
    }
    s.into_bytes()
}

fn p5(vals: &[u8]) -> Vec<u8> {
    let mut b = b"P5 6 4 255\n".to_vec();
    b.extend_from_slice(vals);
    b
}

fn yaml(img: &str, negate: u8, occ: f64, free: f64) -> String {
    format!("image: {img}\nresolution: 0.5\norigin: [-1.0, -1.0, 0.0]\nnegate: {negate}\noccupied_thresh: {occ}\nfree_thresh: {free}\n")
}

fn sg() -> Option<RosStartGoal> {
    Some(RosStartGoal {
        start: Pose {
            x: 0.5,
            y: -0.25,
            theta: 0.0,
        },
        goal: [1.5, -0.25],
        goal_radius: 0.2,
        unknown_occupied: true,
    })
}

#[test]
fn p2_and_p5_give_merged_boxes() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "a.pgm", &p2());
    write(d.path(), "b.pgm", &p5(&PIX));
    for img in ["a.pgm", "b.pgm"] {
        write(d.path(), "m.yaml", yaml(img, 0, 0.65, 0.196).as_bytes());
        let m = load_ros_map(&d.path().join("m.yaml"), sg()).unwrap();
        assert_eq!(m.bounds, [-1.0, -1.0, 2.0, 1.0]);
        let mut b: Vec<_> = m.boxes.iter().map(|b| (b.center, b.size)).collect();
        b.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap());
        // The 2x2 black block (top left) is one box; the grey cell is unknown -> occupied;
        // the single black cell bottom right.
        assert_eq!(
            b,
            vec![
                ([-0.5, 0.5], [1.0, 1.0]),
                ([1.25, 0.25], [0.5, 0.5]),
                ([1.75, -0.75], [0.5, 0.5]),
            ]
        );
    }
}

#[test]
fn thresholds_and_negate() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "a.pgm", &p2());
    // Grey 128 -> p = 1 - 128/255 = 0.498. With occupied_thresh 0.45 it is occupied even when
    // unknown cells are free.
    let mut s = sg().unwrap();
    s.unknown_occupied = false;
    write(d.path(), "m.yaml", yaml("a.pgm", 0, 0.45, 0.2).as_bytes());
    let m = load_ros_map(&d.path().join("m.yaml"), Some(s)).unwrap();
    assert_eq!(m.boxes.len(), 3);
    // occupied_thresh 0.65, free_thresh 0.196: grey is unknown -> free when unknown is free.
    write(d.path(), "m.yaml", yaml("a.pgm", 0, 0.65, 0.196).as_bytes());
    let m = load_ros_map(&d.path().join("m.yaml"), Some(s)).unwrap();
    assert_eq!(m.boxes.len(), 2);
    // free_thresh 0.6: grey counts as free even when unknown is occupied.
    write(d.path(), "m.yaml", yaml("a.pgm", 0, 0.65, 0.6).as_bytes());
    let m = load_ros_map(&d.path().join("m.yaml"), sg()).unwrap();
    assert_eq!(m.boxes.len(), 2);
    // Negate: white is occupied, black free.
    let inv: Vec<u8> = PIX
        .iter()
        .map(|&v| if v == 128 { 128 } else { 255 - v })
        .collect();
    write(d.path(), "n.pgm", &p5(&inv));
    write(d.path(), "m.yaml", yaml("n.pgm", 1, 0.65, 0.196).as_bytes());
    let mut s2 = s;
    s2.start = Pose {
        x: 0.5,
        y: -0.25,
        theta: 0.0,
    };
    let m = load_ros_map(&d.path().join("m.yaml"), Some(s2)).unwrap();
    assert_eq!(m.boxes.len(), 2);
}

#[test]
fn side_file_and_world_load() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "a.pgm", &p2());
    write(d.path(), "m.yaml", yaml("a.pgm", 0, 0.65, 0.196).as_bytes());
    write(
        d.path(),
        "m.toml",
        b"name = \"ros-test\"\n[robot]\nstart = [0.5, -0.25, 0.0]\n[goal]\nat = [1.5, -0.25]\n[ros]\nunknown = \"free\"\n",
    );
    let m = Map::load(d.path().join("m.yaml")).unwrap();
    assert_eq!(m.name, "ros-test");
    assert_eq!(m.boxes.len(), 2);
    std::fs::remove_file(d.path().join("m.toml")).unwrap();
    let e = Map::load(d.path().join("m.yaml")).unwrap_err();
    assert!(e.to_string().contains("needs start and goal"), "{e}");
}

/// A block with a notch, drawn as an image: two boxes (the tall block and the notch's cell),
/// which a row-by-row merge would make three.
#[test]
fn a_notched_block_is_the_fewest_boxes() {
    let d = tempfile::tempdir().unwrap();
    #[rustfmt::skip]
    let px = [
        0, 0, 255, 255, 255, 255,
        0, 0, 0, 255, 255, 255,
        0, 0, 255, 255, 255, 255,
        255, 255, 255, 255, 255, 255,
    ];
    write(d.path(), "n.pgm", &p5(&px));
    write(d.path(), "m.yaml", yaml("n.pgm", 0, 0.65, 0.196).as_bytes());
    let m = load_ros_map(&d.path().join("m.yaml"), sg()).unwrap();
    let b: Vec<_> = m.boxes.iter().map(|b| (b.center, b.size)).collect();
    assert_eq!(
        b,
        vec![([-0.5, 0.25], [1.0, 1.5]), ([0.25, 0.25], [0.5, 0.5])]
    );
}
