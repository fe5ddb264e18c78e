//! The laser through the geometry's spatial index against the laser without one: the same
//! bits for every scan, in both builds, on small and large worlds of discs, boxes and walls,
//! from poses inside, on the edge of and outside the world.

use super::tests::{assert_scans_agree_on, sector_masks};
use super::*;
use crate::sim::geom::Indexing;
use crate::sim::mapgen::{generate, MapKind};
use crate::sim::Map;
use rand::{RngExt, SeedableRng};

/// `map`'s geometry with `indexing`.
fn geometry(map: &Map, indexing: Indexing) -> Geometry {
    let mut g = map.geometry();
    g.set_indexing(indexing);
    g
}

fn worlds() -> Vec<Map> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut maps: Vec<Map> = ["maps/barn/barn_1.json", "maps/fig5-rooms.toml"]
        .iter()
        .map(|f| Map::load(root.join(f)).unwrap())
        .collect();
    for (kind, size, n) in [
        (MapKind::Circles, 30.0, 900),
        (MapKind::Boxes, 30.0, 500),
        (MapKind::Rooms, 20.0, 300),
    ] {
        maps.push(generate(3, [size, size], n, kind).unwrap());
    }
    maps
}

#[test]
fn the_index_changes_no_bit_of_any_scan() {
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(11);
    let masks = sector_masks();
    for map in worlds() {
        let never = geometry(&map, Indexing::Never);
        let indexed = [Indexing::Always, Indexing::Auto].map(|i| geometry(&map, i));
        assert!(indexed[0].indexed() && !never.indexed());
        let [x0, y0, x1, y1] = map.bounds;
        let (mut a, mut b) = (Laser::new(), Laser::new());
        for k in 0..60 {
            // A few poses outside the world, where every group may be out of range.
            let m = if k % 10 == 0 { 8.0 } else { 0.0 };
            let p = [
                rng.random_range(x0 - m..x1 + m),
                rng.random_range(y0 - m..y1 + m),
            ];
            let th = rng.random_range(-4.0..4.0);
            for g in &indexed {
                assert_scans_agree_on([(&mut a, g), (&mut b, &never)], p, th, &masks);
            }
        }
    }
}

/// The index does cull: a scan in a large world sets up a small share of its groups.
#[test]
fn the_index_visits_only_nearby_groups() {
    let map = generate(4, [60.0, 60.0], 3000, MapKind::Circles).unwrap();
    let g = map.geometry();
    assert!(g.indexed());
    let mut l = Laser::new();
    l.scan(&g, [30.0, 30.0], 0.0, None, &mut vec![0.0; SCAN_BEAMS]);
    let tested = l.prims.disc_entries.len() * LANES;
    let groups = g.circles().len().div_ceil(LANES);
    assert!(0 < tested && tested * 5 < groups, "{tested} of {groups}");
}
