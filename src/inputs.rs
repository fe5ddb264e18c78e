//! The Table 3 input layout: where each terminal in1..in14 lives in the flat input buffer.
//!
//! Every consumer (interpreter, JIT, compiled controllers, simulator) agrees on one flat `[f64]`
//! buffer of [`INPUT_LEN`] values. The scan fifths in10..in14 are views into in9, not copies,
//! so the simulator writes the scan once.

/// Number of beams of the laser (thesis §4.1).
pub const SCAN_BEAMS: usize = 680;
/// Beams in one fifth of the scan (in10..in14).
pub const FIFTH: usize = SCAN_BEAMS / 5;
/// Laser range in metres; a beam with no return reads this.
pub const LASER_RANGE: f64 = 5.6;
/// Distance at which the thesis starts penalising (in8).
pub const DANGER_DISTANCE: f64 = 0.2;

/// Offsets into the flat input buffer.
pub const WHEELS: usize = 0; // in1, 2 values
pub const GOAL_XYZ: usize = 2; // in2, 3 values
pub const GOAL_TAN: usize = 5; // in3, 1 value
pub const GOAL_DIST: usize = 6; // in4, 1 value
pub const ONES: usize = 7; // in5, [1, 1]
pub const ZEROS: usize = 9; // in6, [0, 0]
pub const RANGE: usize = 11; // in7, [5.6]
pub const DANGER: usize = 12; // in8, [0.2]
pub const SCAN: usize = 13; // in9, 680 values, leftmost beam first
/// Length of the flat input buffer.
pub const INPUT_LEN: usize = SCAN + SCAN_BEAMS;

/// Where terminal `in{k}` (1-based, 1..=14) lives: `(offset, len)`, or `None` for an unknown k.
pub fn terminal_slot(k: usize) -> Option<(usize, usize)> {
    Some(match k {
        1 => (WHEELS, 2),
        2 => (GOAL_XYZ, 3),
        3 => (GOAL_TAN, 1),
        4 => (GOAL_DIST, 1),
        5 => (ONES, 2),
        6 => (ZEROS, 2),
        7 => (RANGE, 1),
        8 => (DANGER, 1),
        9 => (SCAN, SCAN_BEAMS),
        10..=14 => (SCAN + (k - 10) * FIFTH, FIFTH),
        _ => return None,
    })
}

/// The constant terminals' values (in5..in8), keyed by terminal number.
pub fn constant_value(k: usize) -> Option<&'static [f64]> {
    match k {
        5 => Some(&[1.0, 1.0]),
        6 => Some(&[0.0, 0.0]),
        7 => Some(&[LASER_RANGE]),
        8 => Some(&[DANGER_DISTANCE]),
        _ => None,
    }
}

/// A zeroed input buffer with the constants in5..in8 filled in.
pub fn new_buffer() -> Vec<f64> {
    let mut buf = vec![0.0; INPUT_LEN];
    fill_constants(&mut buf);
    buf
}

/// Writes the constant terminals into `buf`.
pub fn fill_constants(buf: &mut [f64]) {
    for k in 5..=8 {
        let (off, len) = terminal_slot(k).expect("constant terminal");
        buf[off..off + len].copy_from_slice(constant_value(k).expect("constant"));
    }
}

/// Fills the goal terminals in2..in4 from the goal's position in the robot frame
/// (x forward, y left, metres). in3 is −tan α with α the goal's polar angle (atan2(y, x)).
pub fn fill_goal(buf: &mut [f64], gx: f64, gy: f64) {
    buf[GOAL_XYZ] = gx;
    buf[GOAL_XYZ + 1] = gy;
    buf[GOAL_XYZ + 2] = 0.0;
    buf[GOAL_TAN] = -gy.atan2(gx).tan();
    buf[GOAL_DIST] = gx.hypot(gy);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fifths_tile_the_scan() {
        let mut next = SCAN;
        for k in 10..=14 {
            let (off, len) = terminal_slot(k).unwrap();
            assert_eq!(off, next);
            assert_eq!(len, 136);
            next += len;
        }
        assert_eq!(next, INPUT_LEN);
    }

    #[test]
    fn goal_terms() {
        let mut b = new_buffer();
        fill_goal(&mut b, 3.0, 4.0);
        assert_eq!(b[GOAL_DIST], 5.0);
        assert!((b[GOAL_TAN] - (-4.0 / 3.0)).abs() < 1e-12);
        assert_eq!(&b[ONES..ONES + 2], &[1.0, 1.0]);
    }
}
