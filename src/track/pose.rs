//! Where a hand-held camera has put the picture: moved by (dx, dy) and turned by a roll θ about
//! the frame's centre c, so that the point p of the background's picture is shown at
//!
//! P(p) = c + R(θ)(p − c) + d,
//!
//! with R(θ) the rotation taking x toward y (clockwise as displayed, y pointing down).
//! Coordinates are the tracker's: pixel k covers [k, k + 1], its centre at k + 0.5.
//!
//! A phone held in a hand turns about its axis as well as swaying: a roll of 0.3° moves the
//! corners of a 720p frame by 3.8 px against its centre, and a ball 500 px from the centre by
//! 2.6 px, which a translation alone leaves in the track (r̂ 0.830 for 0.800 on a render).

/// A camera's pose against the background's picture (see the module's doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// The shift d (px, right and down).
    pub dx: f64,
    pub dy: f64,
    /// The roll θ (rad, x toward y).
    pub roll: f64,
    /// The centre c it turns about: the frame's (px).
    pub cx: f64,
    pub cy: f64,
}

impl CameraPose {
    /// The pose of a camera that has not moved, in a `width` × `height` frame.
    pub fn still(width: usize, height: usize) -> Self {
        CameraPose::shifted(width, height, (0.0, 0.0))
    }

    /// A pose that only shifts the picture by `d` (px).
    pub fn shifted(width: usize, height: usize, d: (f64, f64)) -> Self {
        CameraPose {
            dx: d.0,
            dy: d.1,
            roll: 0.0,
            cx: width as f64 / 2.0,
            cy: height as f64 / 2.0,
        }
    }

    /// The shift d (px).
    pub fn shift(&self) -> (f64, f64) {
        (self.dx, self.dy)
    }

    /// P(p): where the frame shows the point `p` of the background's picture.
    pub fn to_frame(&self, p: (f64, f64)) -> (f64, f64) {
        if self.roll == 0.0 {
            // Exactly the shift (no rounding through the centre).
            return (p.0 + self.dx, p.1 + self.dy);
        }
        let (sin, cos) = self.roll.sin_cos();
        let (u, v) = (p.0 - self.cx, p.1 - self.cy);
        (
            self.cx + cos * u - sin * v + self.dx,
            self.cy + sin * u + cos * v + self.dy,
        )
    }

    /// P⁻¹(q): the point of the background's picture that the frame shows at `q`.
    pub fn to_background(&self, q: (f64, f64)) -> (f64, f64) {
        self.inverse().to_frame(q)
    }

    /// P⁻¹ = c + R(−θ)(q − c) − R(−θ)d.
    pub fn inverse(&self) -> CameraPose {
        let (sin, cos) = self.roll.sin_cos();
        CameraPose {
            dx: -(cos * self.dx + sin * self.dy),
            dy: -(-sin * self.dx + cos * self.dy),
            roll: -self.roll,
            ..*self
        }
    }

    /// `self` after `first` (both about the same centre): self(first(p)) =
    /// c + R(θ₂ + θ₁)(p − c) + R(θ₂)d₁ + d₂.
    pub fn after(&self, first: &CameraPose) -> CameraPose {
        let (sin, cos) = self.roll.sin_cos();
        CameraPose {
            dx: cos * first.dx - sin * first.dy + self.dx,
            dy: sin * first.dx + cos * first.dy + self.dy,
            roll: self.roll + first.roll,
            ..*self
        }
    }

    /// The farthest it moves a point of the frame (px): the shift plus what the roll adds at a
    /// corner (the centre being the frame's).
    pub fn reach_px(&self) -> f64 {
        self.dx.hypot(self.dy) + self.roll.abs() * self.cx.hypot(self.cy)
    }

    /// The farthest two poses put a point of the frame apart (px): the reach of one against the
    /// other.
    pub fn distance_px(&self, other: &CameraPose) -> f64 {
        self.after(&other.inverse()).reach_px()
    }

    /// The pose between `a` (weight 1 − `s`) and `b` (weight `s`), each part linearly: for the
    /// frames between two measured ones.
    pub fn between(a: &CameraPose, b: &CameraPose, s: f64) -> CameraPose {
        let mix = |p: f64, q: f64| p + (q - p) * s;
        CameraPose {
            dx: mix(a.dx, b.dx),
            dy: mix(a.dy, b.dy),
            roll: mix(a.roll, b.roll),
            ..*a
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn near(a: (f64, f64), b: (f64, f64)) -> bool {
        (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9
    }

    #[test]
    fn a_pose_turns_about_the_centre_then_shifts() {
        let p = CameraPose {
            dx: 2.0,
            dy: -1.0,
            roll: std::f64::consts::FRAC_PI_2,
            cx: 100.0,
            cy: 50.0,
        };
        // The centre only shifts; a point right of it is turned below it (x toward y).
        assert!(near(p.to_frame((100.0, 50.0)), (102.0, 49.0)));
        assert!(near(p.to_frame((110.0, 50.0)), (102.0, 59.0)));
        assert!(near(p.to_frame((100.0, 60.0)), (92.0, 49.0)));
    }

    #[test]
    fn the_inverse_and_the_composition_undo_and_chain_poses() {
        let a = CameraPose {
            dx: 3.5,
            dy: -2.25,
            roll: 0.013,
            cx: 640.0,
            cy: 360.0,
        };
        let b = CameraPose {
            dx: -1.0,
            dy: 4.0,
            roll: -0.02,
            ..a
        };
        for p in [(0.0, 0.0), (1280.0, 720.0), (333.3, 91.7)] {
            assert!(near(a.to_background(a.to_frame(p)), p));
            assert!(near(a.to_frame(a.to_background(p)), p));
            assert!(near(b.after(&a).to_frame(p), b.to_frame(a.to_frame(p))));
        }
        assert!(a.distance_px(&a) < 1e-12);
        // A shift alone reaches its length; a roll its angle times the half-diagonal.
        assert!((CameraPose::shifted(1280, 720, (3.0, 4.0)).reach_px() - 5.0).abs() < 1e-12);
        let turned = CameraPose {
            roll: 0.01,
            ..CameraPose::still(1280, 720)
        };
        assert!((turned.reach_px() - 0.01 * 640f64.hypot(360.0)).abs() < 1e-12);
    }

    #[test]
    fn a_pose_between_two_is_each_part_between_theirs() {
        let a = CameraPose::shifted(100, 100, (1.0, 2.0));
        let b = CameraPose {
            dx: 3.0,
            dy: -2.0,
            roll: 0.1,
            ..a
        };
        let m = CameraPose::between(&a, &b, 0.25);
        assert!((m.dx - 1.5).abs() < 1e-12 && (m.dy - 1.0).abs() < 1e-12);
        assert!((m.roll - 0.025).abs() < 1e-12);
        assert_eq!(CameraPose::between(&a, &b, 0.0), a);
    }
}
