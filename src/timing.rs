//! When a pixel was exposed: the rolling shutter of a phone's sensor (pure).
//!
//! A CMOS sensor reads its rows one after another: row ρ of a stored (sensor) frame of height
//! H_s is exposed at t_frame + (ρ/H_s)·τ, τ the full-frame readout time (5–33 ms on phones, always
//! under the frame interval). The frame's timestamp is taken as the exposure of the first row
//! read; a constant offset between that and the container's timestamp only shifts the video
//! against the sound, which `--sync` measures.
//!
//! The rows are the *stored* frame's. A phone held upright stores a landscape frame with a ±90°
//! display rotation, so in the displayed (upright) frame the readout runs along x: a vertical drop
//! filmed that way is barely skewed, the same drop filmed in landscape is. The direction is taken
//! from the display matrix, never assumed.

use crate::error::{Error, Result};

/// The direction the readout sweeps the displayed frame: from its first line to its last.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ReadoutAxis {
    /// Top to bottom (a landscape recording displayed as stored: displayed +y).
    Down,
    /// Bottom to top (stored upside down: rotation 180°; displayed −y).
    Up,
    /// Left to right (displayed +x).
    Right,
    /// Right to left (displayed −x).
    Left,
}

impl ReadoutAxis {
    /// The displayed direction of the stored frame's rows under the display symmetry `o`
    /// (displayed pixel (X, Y) shows stored row sy = v or H−1−v, v = X if `o.transpose` else Y).
    /// A phone held upright (ffprobe `rotation=-90`, a quarter turn clockwise) reads its stored
    /// rows from the displayed right edge to the left: `Left`.
    pub fn of_orientation(o: crate::orientation::Orientation) -> ReadoutAxis {
        match (o.transpose, o.flip_y) {
            (false, false) => ReadoutAxis::Down,
            (false, true) => ReadoutAxis::Up,
            (true, false) => ReadoutAxis::Right,
            (true, true) => ReadoutAxis::Left,
        }
    }

    /// How far through the readout the displayed point (x, y) is, 0 to 1, in a displayed frame
    /// of `width` × `height` px (pixel (i, j) covers [i, i+1) × [j, j+1)).
    pub fn fraction(self, x: f64, y: f64, width: f64, height: f64) -> f64 {
        let f = match self {
            ReadoutAxis::Down => y / height,
            ReadoutAxis::Up => 1.0 - y / height,
            ReadoutAxis::Right => x / width,
            ReadoutAxis::Left => 1.0 - x / width,
        };
        f.clamp(0.0, 1.0)
    }

    /// Whether the readout runs along the displayed x axis (else along y).
    pub fn along_x(self) -> bool {
        matches!(self, ReadoutAxis::Right | ReadoutAxis::Left)
    }

    /// `+y`, `-y`, `+x` or `-x`: the displayed axis and its sign.
    pub fn label(self) -> &'static str {
        match self {
            ReadoutAxis::Down => "+y",
            ReadoutAxis::Up => "-y",
            ReadoutAxis::Right => "+x",
            ReadoutAxis::Left => "-x",
        }
    }
}

impl std::str::FromStr for ReadoutAxis {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "+y" | "y" | "down" => Ok(ReadoutAxis::Down),
            "-y" | "up" => Ok(ReadoutAxis::Up),
            "+x" | "x" | "right" => Ok(ReadoutAxis::Right),
            "-x" | "left" => Ok(ReadoutAxis::Left),
            other => Err(Error::invalid(
                "readout axis",
                other,
                "+y (top to bottom), -y, +x (left to right) or -x, in the displayed frame",
            )),
        }
    }
}

/// A rolling shutter: the full-frame readout τ and its direction in a displayed frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shutter {
    pub readout_s: f64,
    pub axis: ReadoutAxis,
    /// The displayed frame's size (px).
    pub width: f64,
    pub height: f64,
}

impl Shutter {
    /// The delay (s) after the frame's timestamp at which the displayed point (x, y) was exposed.
    pub fn delay_s(&self, x: f64, y: f64) -> f64 {
        self.readout_s * self.axis.fraction(x, y, self.width, self.height)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_readout_follows_the_stored_rows_through_the_display_matrix() {
        use crate::orientation::DisplayMatrix;
        // Rotation matrices in 16.16 as a QuickTime `tkhd` holds them (a b u; c d v; x y w).
        let one = 1 << 16;
        let w = 1 << 30;
        let turn = |a: i32, b: i32, c: i32, d: i32| {
            ReadoutAxis::of_orientation(
                DisplayMatrix::from_entries([a, b, 0, c, d, 0, 0, 0, w]).orientation,
            )
        };
        assert_eq!(turn(one, 0, 0, one), ReadoutAxis::Down);
        // ffprobe rotation = -90 (an upright phone): shown turned a quarter clockwise.
        assert_eq!(turn(0, one, -one, 0), ReadoutAxis::Left);
        assert_eq!(turn(0, -one, one, 0), ReadoutAxis::Right);
        assert_eq!(turn(-one, 0, 0, -one), ReadoutAxis::Up);
        // The stored row of a displayed point, from the orientation's own mapping, agrees.
        for m in [
            [one, 0, 0, one],
            [0, one, -one, 0],
            [0, -one, one, 0],
            [-one, 0, 0, -one],
            [-one, 0, 0, one],
        ] {
            let dm = DisplayMatrix::from_entries([m[0], m[1], 0, m[2], m[3], 0, 0, 0, w]);
            let o = dm.orientation;
            let (sw, sh) = (64usize, 48usize);
            let (dw, dh) = o.displayed_size(sw, sh);
            let axis = ReadoutAxis::of_orientation(o);
            for (x, y) in [(3usize, 5usize), (40, 10), (10, 40), (0, 0)] {
                if x >= dw || y >= dh {
                    continue;
                }
                let (_, sy) = o.stored_pixel(x, y, sw, sh);
                let f = axis.fraction(x as f64 + 0.5, y as f64 + 0.5, dw as f64, dh as f64);
                assert!(
                    (f - (sy as f64 + 0.5) / sh as f64).abs() < 1e-12,
                    "{m:?} ({x},{y})"
                );
            }
        }
    }

    #[test]
    fn a_point_is_exposed_as_far_into_the_readout_as_its_line() {
        let (w, h) = (1920.0, 1080.0);
        let s = Shutter {
            readout_s: 0.016,
            axis: ReadoutAxis::Down,
            width: w,
            height: h,
        };
        assert_eq!(s.delay_s(100.0, 0.0), 0.0);
        assert!((s.delay_s(5.0, 540.0) - 0.008).abs() < 1e-15);
        assert!((s.delay_s(1900.0, 1080.0) - 0.016).abs() < 1e-15);
        let left = Shutter {
            axis: ReadoutAxis::Left,
            ..s
        };
        assert!((left.delay_s(480.0, 7.0) - 0.012).abs() < 1e-15);
        assert_eq!(ReadoutAxis::Up.fraction(0.0, 270.0, w, h), 0.75);
        assert_eq!(ReadoutAxis::Right.fraction(960.0, 3.0, w, h), 0.5);
        // Off the frame: clamped to the first or last line.
        assert_eq!(ReadoutAxis::Down.fraction(0.0, -3.0, w, h), 0.0);
        for a in ["+y", "-y", "+x", "-x"] {
            assert_eq!(a.parse::<ReadoutAxis>().unwrap().label(), a);
        }
        assert!("z".parse::<ReadoutAxis>().is_err());
    }
}
