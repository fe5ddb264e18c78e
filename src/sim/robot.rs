//! The differential-drive robot's physical parameters and the output rule that turns a
//! program's output vector into wheel speeds.

use serde::{Deserialize, Serialize};

/// Physical parameters of the differential-drive robot (modelled on V-REP's dr12) and its laser.
///
/// Every field has a default (see `docs/semantics.md`); a `[robot]` table in a map or experiment file
/// overrides single fields.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// Wheel radius in metres.
    pub wheel_radius: f64,
    /// Distance between the two wheels' contact points in metres.
    pub axle_length: f64,
    /// Radius of the round body in metres (the collision shape, centred on the axle midpoint).
    pub body_radius: f64,
    /// Largest wheel speed magnitude in rad/s; the output rule clamps to ±this.
    pub max_wheel_speed: f64,
    /// Laser position in the robot frame `[forward, left]`, metres.
    pub laser_offset: [f64; 2],
}

/// dr12 wheel radius (m).
pub const DEFAULT_WHEEL_RADIUS: f64 = 0.043;
/// dr12 wheel separation (m).
pub const DEFAULT_AXLE_LENGTH: f64 = 0.154;
/// dr12 body radius (m).
pub const DEFAULT_BODY_RADIUS: f64 = 0.1;
/// The V-REP scene's cruise speed, 200°/s per wheel, in rad/s.
pub const CRUISE_WHEEL_SPEED: f64 = 200.0 * std::f64::consts::PI / 180.0;
/// Default maximum wheel speed: twice the cruise speed (400°/s ≈ 6.98 rad/s ≈ 0.30 m/s).
pub const DEFAULT_MAX_WHEEL_SPEED: f64 = 2.0 * CRUISE_WHEEL_SPEED;

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            wheel_radius: DEFAULT_WHEEL_RADIUS,
            axle_length: DEFAULT_AXLE_LENGTH,
            body_radius: DEFAULT_BODY_RADIUS,
            max_wheel_speed: DEFAULT_MAX_WHEEL_SPEED,
            laser_offset: [0.0, 0.0],
        }
    }
}

impl RobotParams {
    /// Checks that every parameter is finite and positive where it must be.
    pub fn validate(&self) -> Result<(), String> {
        self.check().map_err(|(_, message)| message)
    }

    /// [`RobotParams::validate`] with the offending field's name (`wheel_radius`, …), so that
    /// a file's error can point at its key.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let pos = [
            ("wheel_radius", self.wheel_radius),
            ("axle_length", self.axle_length),
            ("body_radius", self.body_radius),
            ("max_wheel_speed", self.max_wheel_speed),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err((
                    name,
                    format!("robot.{name} must be finite and > 0, got {v}"),
                ));
            }
        }
        if !self.laser_offset.iter().all(|v| v.is_finite()) {
            return Err(("laser_offset", "robot.laser_offset must be finite".into()));
        }
        Ok(())
    }

    /// Forward speed (m/s) and yaw rate (rad/s) for wheel speeds `[left, right]` in rad/s.
    ///
    /// The one definition of the conversion: compiled `--drive twist` controllers compute it
    /// with the same IEEE operations in the same order (`src/compile/glue.c`), so their
    /// `[v, ω]` is bit for bit this function of the interpreter's wheel speeds.
    #[inline]
    pub fn body_velocity(&self, wheels: [f64; 2]) -> (f64, f64) {
        let v = self.wheel_radius * 0.5 * (wheels[0] + wheels[1]);
        let w = self.wheel_radius * (wheels[1] - wheels[0]) / self.axle_length;
        (v, w)
    }

    /// Wheel speeds `[left, right]` (rad/s) for a forward speed `v` (m/s) and yaw rate `w`
    /// (rad/s): the inverse of [`RobotParams::body_velocity`], up to rounding (a round trip
    /// may differ in the last bits). Compiled controllers read a `twist` input with it.
    #[inline]
    pub fn wheels_for_velocity(&self, v: f64, w: f64) -> [f64; 2] {
        let half = w * self.axle_length * 0.5;
        [
            (v - half) / self.wheel_radius,
            (v + half) / self.wheel_radius,
        ]
    }

    /// Largest forward speed in m/s.
    pub fn max_linear_speed(&self) -> f64 {
        self.wheel_radius * self.max_wheel_speed
    }

    /// The largest `|v|` (m/s) and `|ω|` (rad/s) the output rule allows: both wheels at the
    /// maximum, and the wheels at opposite maxima. Computed by [`RobotParams::body_velocity`],
    /// so they are exactly what a controller answers at those extremes; `(v, ω)` pairs lie
    /// in the diamond `|v|/v_max + |ω|/ω_max ≤ 1`.
    pub fn velocity_limits(&self) -> (f64, f64) {
        let m = self.max_wheel_speed;
        (self.body_velocity([m, m]).0, self.body_velocity([-m, m]).1)
    }
}

/// The output rule: maps a controller's raw output vector to wheel speeds `[left, right]` (rad/s).
///
/// `v[0]` is the left wheel, `v[1]` the right; a length-1 vector drives both wheels with `v[0]`;
/// an empty vector stops; extra elements are ignored. NaN becomes 0, everything else (±inf
/// included) is clamped to `[-max_speed, max_speed]`.
#[inline]
pub fn wheels_from_output(v: &[f64], max_speed: f64) -> [f64; 2] {
    #[inline]
    fn clean(x: f64, m: f64) -> f64 {
        if x.is_nan() {
            0.0
        } else {
            x.clamp(-m, m)
        }
    }
    match v {
        [] => [0.0, 0.0],
        [a] => {
            let a = clean(*a, max_speed);
            [a, a]
        }
        [a, b, ..] => [clean(*a, max_speed), clean(*b, max_speed)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_rule() {
        let m = 7.0;
        assert_eq!(wheels_from_output(&[], m), [0.0, 0.0]);
        assert_eq!(wheels_from_output(&[1.5], m), [1.5, 1.5]);
        assert_eq!(wheels_from_output(&[1.0, -2.0, 99.0], m), [1.0, -2.0]);
        assert_eq!(wheels_from_output(&[f64::NAN, 3.0], m), [0.0, 3.0]);
        assert_eq!(wheels_from_output(&[f64::NAN], m), [0.0, 0.0]);
        assert_eq!(
            wheels_from_output(&[f64::INFINITY, f64::NEG_INFINITY], m),
            [7.0, -7.0]
        );
        assert_eq!(wheels_from_output(&[100.0, -100.0], m), [7.0, -7.0]);
        assert_eq!(wheels_from_output(&[-0.0, 7.0], m), [-0.0, 7.0]);
    }

    #[test]
    fn defaults_are_valid_and_cruise_is_half_max() {
        let p = RobotParams::default();
        p.validate().unwrap();
        assert!((p.max_wheel_speed - 2.0 * CRUISE_WHEEL_SPEED).abs() < 1e-12);
        let (v, w) = p.body_velocity([CRUISE_WHEEL_SPEED; 2]);
        assert!((v - 0.043 * CRUISE_WHEEL_SPEED).abs() < 1e-12);
        assert_eq!(w, 0.0);
    }

    #[test]
    fn robot_table_overrides_single_fields() {
        let p: RobotParams = toml::from_str("body_radius = 0.2").unwrap();
        assert_eq!(p.body_radius, 0.2);
        assert_eq!(p.wheel_radius, DEFAULT_WHEEL_RADIUS);
        assert!(toml::from_str::<RobotParams>("bogus = 1").is_err());
    }

    #[test]
    fn twist_conversion_round_trips_and_limits_are_extremes() {
        let p = RobotParams::default();
        for wheels in [[1.0, 2.0], [-3.5, 6.0], [0.0, -0.0], [6.9, 6.9]] {
            let (v, w) = p.body_velocity(wheels);
            let back = p.wheels_for_velocity(v, w);
            assert!((back[0] - wheels[0]).abs() < 1e-12 && (back[1] - wheels[1]).abs() < 1e-12);
        }
        let (vmax, wmax) = p.velocity_limits();
        assert!((vmax - 0.043 * DEFAULT_MAX_WHEEL_SPEED).abs() < 1e-15);
        assert!((wmax - 2.0 * 0.043 * DEFAULT_MAX_WHEEL_SPEED / 0.154).abs() < 1e-12);
        assert!(p.check().is_ok());
        let bad = RobotParams {
            axle_length: -1.0,
            ..p
        };
        assert_eq!(bad.check().unwrap_err().0, "axle_length");
    }
}
