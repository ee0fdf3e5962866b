//! How a stored video frame is shown: the display matrix of the container (ISO-BMFF `tkhd`,
//! FFmpeg's `AV_PKT_DATA_DISPLAYMATRIX` side data) reduced to one of the eight turns and flips of
//! a rectangle, and applied to frames.
//!
//! Why here and not in the decoder: Debian 12's OpenCV 4.6 turns ±90° matrices the wrong way
//! (opencv/opencv#22088), and FFmpeg 5.1's own player ignores a mirror; the matrix's meaning is
//! fixed by the QuickTime file format, so ricochet applies it itself.
//!
//! The matrix maps a stored point (p, q) (x right, y down) to the displayed one as the row vector
//! `[p q 1]·M`: p′ = a·p + c·q + x, q′ = b·p + d·q + y, with `M = [a b u; c d v; x y w]` in 16.16
//! fixed point (u, v, w in 2.30). Only the 2×2 part matters for the frame's content.

/// One of the eight symmetries of a rectangle: displayed pixel (X, Y) shows stored pixel
/// (sx, sy), where (u, v) = (Y, X) if `transpose` else (X, Y), sx = W−1−u if `flip_x` else u,
/// sy = H−1−v if `flip_y` else v (W × H the stored size).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Orientation {
    pub transpose: bool,
    pub flip_x: bool,
    pub flip_y: bool,
}

/// What a display matrix says, as a user would read it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DisplayMatrix {
    /// The clockwise turn the matrix applies (degrees, in (−180, 180]), as a player shows it;
    /// ffprobe prints the opposite sign as `rotation`.
    pub rotation_cw_deg: f64,
    /// True when the matrix mirrors the picture (negative determinant).
    pub mirrored: bool,
    /// The symmetry applied to frames: the matrix's own when it is one, else the nearest quarter
    /// turn (see [`DisplayMatrix::exact`]).
    pub orientation: Orientation,
    /// False when the matrix is no multiple of a quarter turn (or is degenerate): the frames are
    /// then shown at the nearest quarter turn and the caller should say so.
    pub exact: bool,
}

impl Orientation {
    /// No change.
    pub const IDENTITY: Orientation = Orientation {
        transpose: false,
        flip_x: false,
        flip_y: false,
    };

    /// The displayed size of a stored `w × h` frame.
    pub fn displayed_size(&self, w: usize, h: usize) -> (usize, usize) {
        if self.transpose {
            (h, w)
        } else {
            (w, h)
        }
    }

    /// The stored pixel shown at displayed pixel (X, Y) of a stored `w × h` frame.
    pub fn stored_pixel(&self, x: usize, y: usize, w: usize, h: usize) -> (usize, usize) {
        let (u, v) = if self.transpose { (y, x) } else { (x, y) };
        (
            if self.flip_x { w - 1 - u } else { u },
            if self.flip_y { h - 1 - v } else { v },
        )
    }

    /// A point of the stored frame (continuous pixel coordinates, pixel centres at k + 0.5) in
    /// the displayed frame: the inverse of [`Orientation::stored_pixel`] for points.
    pub fn displayed_point(&self, sx: f64, sy: f64, w: usize, h: usize) -> (f64, f64) {
        let u = if self.flip_x { w as f64 - sx } else { sx };
        let v = if self.flip_y { h as f64 - sy } else { sy };
        if self.transpose {
            (v, u)
        } else {
            (u, v)
        }
    }

    /// Writes the displayed frame of a stored `w × h` frame of `channels` bytes per pixel
    /// (rows packed) into `out`, resized to fit.
    pub fn apply(&self, stored: &[u8], w: usize, h: usize, channels: usize, out: &mut Vec<u8>) {
        let (dw, dh) = self.displayed_size(w, h);
        out.resize(dw * dh * channels, 0);
        if stored.len() < w * h * channels {
            return;
        }
        // Row by row of the output: along a displayed row the stored pixel moves by a fixed
        // stride (±channels along a stored row, or ±a stored row's bytes down a column).
        let row_bytes = w * channels;
        for y in 0..dh {
            let (sx0, sy0) = self.stored_pixel(0, y, w, h);
            let start = (sy0 * w + sx0) * channels;
            let step: isize = match (self.transpose, self.flip_x, self.flip_y) {
                (false, false, _) => channels as isize,
                (false, true, _) => -(channels as isize),
                (true, _, false) => row_bytes as isize,
                (true, _, true) => -(row_bytes as isize),
            };
            let dst = &mut out[y * dw * channels..(y + 1) * dw * channels];
            let mut at = start as isize;
            for px in dst.chunks_exact_mut(channels) {
                let a = at as usize;
                px.copy_from_slice(&stored[a..a + channels]);
                at += step;
            }
        }
    }
}

impl DisplayMatrix {
    /// No matrix: the frame as stored.
    pub const NONE: DisplayMatrix = DisplayMatrix {
        rotation_cw_deg: 0.0,
        mirrored: false,
        orientation: Orientation::IDENTITY,
        exact: true,
    };

    /// Reads the nine 32-bit entries of a display matrix (FFmpeg's side data, native order).
    pub fn from_entries(m: [i32; 9]) -> DisplayMatrix {
        let fx = |v: i32| v as f64 / 65536.0;
        let (a, b, c, d) = (fx(m[0]), fx(m[1]), fx(m[3]), fx(m[4]));
        let det = a * d - b * c;
        if !(det.is_finite() && det.abs() > 1e-9) {
            return DisplayMatrix {
                exact: false,
                ..DisplayMatrix::NONE
            };
        }
        let mirrored = det < 0.0;
        // The image of the stored y axis, (c, d), turned clockwise from (0, 1) on a y-down
        // screen; a mirror, if any, flips x before the turn.
        let rotation = (-c).atan2(d).to_degrees();
        let turns = (rotation / 90.0).round();
        let scale = a.hypot(b);
        let on_quarter = |v: f64| v.abs() < 1e-3 || (v.abs() - 1.0).abs() < 1e-3;
        let exact = [a, b, c, d].iter().all(|v| on_quarter(v / scale))
            && (a.hypot(b) - c.hypot(d)).abs() < 1e-3 * scale;
        // The nearest symmetry: the turn by `turns` quarters, after the mirror if any.
        let (sin, cos) = (
            (turns * 90.0).to_radians().sin().round(),
            (turns * 90.0).to_radians().cos().round(),
        );
        let (c, d) = (-sin, cos);
        let (a, b) = if mirrored { (-cos, -sin) } else { (cos, sin) };
        // Inverse map (the 2×2 part is orthogonal): p = a·p′ + b·q′, q = c·p′ + d·q′ (plus
        // offsets), so a zero `a` means the stored x follows the displayed y.
        let orientation = if a == 0.0 {
            Orientation {
                transpose: true,
                flip_x: b < 0.0,
                flip_y: c < 0.0,
            }
        } else {
            Orientation {
                transpose: false,
                flip_x: a < 0.0,
                flip_y: d < 0.0,
            }
        };
        let rotation_cw_deg = if exact { 90.0 * turns } else { rotation };
        DisplayMatrix {
            rotation_cw_deg: if rotation_cw_deg <= -180.0 {
                rotation_cw_deg + 360.0
            } else {
                rotation_cw_deg
            },
            mirrored,
            orientation,
            exact,
        }
    }

    /// Reads the 36 bytes of FFmpeg's display-matrix side data (native-endian i32s).
    pub fn from_side_data(bytes: &[u8]) -> Option<DisplayMatrix> {
        if bytes.len() < 36 {
            return None;
        }
        let mut m = [0i32; 9];
        for (k, v) in m.iter_mut().enumerate() {
            *v = i32::from_ne_bytes(bytes[4 * k..4 * k + 4].try_into().ok()?);
        }
        Some(DisplayMatrix::from_entries(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ONE: i32 = 1 << 16;

    /// The matrix of a clockwise turn by `k` quarter turns (QuickTime: p′ = a p + c q).
    fn turn_matrix(k: i64) -> [i32; 9] {
        let (a, b, c, d) = match k.rem_euclid(4) {
            0 => (ONE, 0, 0, ONE),
            1 => (0, ONE, -ONE, 0),
            2 => (-ONE, 0, 0, -ONE),
            _ => (0, -ONE, ONE, 0),
        };
        [a, b, 0, c, d, 0, 0, 0, 1 << 30]
    }

    /// Applies the matrix to a point the way the file format defines it, then moves the picture
    /// so that its corner is at the origin: the reference `Orientation` must agree with.
    fn reference_display(m: [i32; 9], w: usize, h: usize, sx: f64, sy: f64) -> (f64, f64) {
        let f = |v: i32| v as f64 / 65536.0;
        let map = |p: f64, q: f64| (f(m[0]) * p + f(m[3]) * q, f(m[1]) * p + f(m[4]) * q);
        let corners = [
            (0.0, 0.0),
            (w as f64, 0.0),
            (0.0, h as f64),
            (w as f64, h as f64),
        ];
        let min_x = corners
            .iter()
            .map(|c| map(c.0, c.1).0)
            .fold(f64::MAX, f64::min);
        let min_y = corners
            .iter()
            .map(|c| map(c.0, c.1).1)
            .fold(f64::MAX, f64::min);
        let (x, y) = map(sx, sy);
        (x - min_x, y - min_y)
    }

    fn all_dihedral_matrices() -> Vec<[i32; 9]> {
        let mut out = Vec::new();
        for k in 0..4 {
            let m = turn_matrix(k);
            out.push(m);
            // The same turn after a mirror of the stored picture (p → −p).
            out.push([-m[0], -m[1], 0, m[3], m[4], 0, 0, 0, 1 << 30]);
        }
        out
    }

    #[test]
    fn every_symmetry_of_the_matrix_moves_points_as_the_file_format_says() {
        let (w, h) = (7usize, 4usize);
        for m in all_dihedral_matrices() {
            let dm = DisplayMatrix::from_entries(m);
            assert!(dm.exact, "{m:?}");
            for (sx, sy) in [(0.5, 0.5), (6.5, 0.5), (2.25, 3.75), (3.0, 1.0)] {
                let got = dm.orientation.displayed_point(sx, sy, w, h);
                let want = reference_display(m, w, h, sx, sy);
                assert!(
                    (got.0 - want.0).abs() < 1e-9 && (got.1 - want.1).abs() < 1e-9,
                    "{m:?} ({sx}, {sy}): {got:?} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn a_pixel_and_its_centre_go_to_the_same_place() {
        let (w, h) = (5usize, 3usize);
        for m in all_dihedral_matrices() {
            let o = DisplayMatrix::from_entries(m).orientation;
            let (dw, dh) = o.displayed_size(w, h);
            for y in 0..dh {
                for x in 0..dw {
                    let (sx, sy) = o.stored_pixel(x, y, w, h);
                    let (px, py) = o.displayed_point(sx as f64 + 0.5, sy as f64 + 0.5, w, h);
                    assert_eq!((px - 0.5, py - 0.5), (x as f64, y as f64), "{o:?}");
                }
            }
        }
    }

    #[test]
    fn apply_moves_every_pixel_where_stored_pixel_says() {
        let (w, h, ch) = (6usize, 4usize, 3usize);
        let stored: Vec<u8> = (0..w * h * ch).map(|i| (i * 7 % 251) as u8).collect();
        for m in all_dihedral_matrices() {
            let o = DisplayMatrix::from_entries(m).orientation;
            let mut out = Vec::new();
            o.apply(&stored, w, h, ch, &mut out);
            let (dw, dh) = o.displayed_size(w, h);
            assert_eq!(out.len(), dw * dh * ch);
            for y in 0..dh {
                for x in 0..dw {
                    let (sx, sy) = o.stored_pixel(x, y, w, h);
                    let a = (y * dw + x) * ch;
                    let b = (sy * w + sx) * ch;
                    assert_eq!(out[a..a + ch], stored[b..b + ch], "{o:?} at ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn the_eight_matrices_give_eight_orientations() {
        let mut seen: Vec<Orientation> = all_dihedral_matrices()
            .into_iter()
            .map(|m| DisplayMatrix::from_entries(m).orientation)
            .collect();
        seen.sort_by_key(|o| (o.transpose, o.flip_x, o.flip_y));
        seen.dedup();
        assert_eq!(seen.len(), 8);
    }

    #[test]
    fn rotations_read_as_a_player_turns_the_picture() {
        // An iPhone held upright stores landscape with ffprobe's rotation = −90: shown turned a
        // quarter clockwise.
        for (k, deg) in [(0, 0.0), (1, 90.0), (2, 180.0), (3, -90.0)] {
            let dm = DisplayMatrix::from_entries(turn_matrix(k));
            assert_eq!(dm.rotation_cw_deg, deg, "{k}");
            assert!(!dm.mirrored);
        }
        let mirror = DisplayMatrix::from_entries([-ONE, 0, 0, 0, ONE, 0, 0, 0, 1 << 30]);
        assert!(mirror.mirrored);
        assert_eq!(mirror.rotation_cw_deg, 0.0);
        assert_eq!(
            mirror.orientation,
            Orientation {
                transpose: false,
                flip_x: true,
                flip_y: false
            }
        );
    }

    #[test]
    fn a_matrix_off_the_quarter_turns_is_not_exact_and_falls_to_the_nearest() {
        // 30° clockwise.
        let (s, c) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
        let e = |v: f64| (v * 65536.0).round() as i32;
        let m = [e(c), e(s), 0, e(-s), e(c), 0, 0, 0, 1 << 30];
        let dm = DisplayMatrix::from_entries(m);
        assert!(!dm.exact);
        assert!((dm.rotation_cw_deg - 30.0).abs() < 0.01);
        assert_eq!(dm.orientation, Orientation::IDENTITY);
        // 80°: the nearest quarter turn is 90°.
        let (s, c) = (80f64.to_radians().sin(), 80f64.to_radians().cos());
        let dm = DisplayMatrix::from_entries([e(c), e(s), 0, e(-s), e(c), 0, 0, 0, 1 << 30]);
        assert!(!dm.exact);
        assert_eq!(
            dm.orientation,
            DisplayMatrix::from_entries(turn_matrix(1)).orientation
        );
    }

    #[test]
    fn degenerate_matrices_do_not_panic() {
        for m in [
            [0; 9],
            [i32::MIN; 9],
            [i32::MAX; 9],
            [1, 0, 0, 0, 0, 0, 0, 0, 0],
        ] {
            let dm = DisplayMatrix::from_entries(m);
            let _ = dm.orientation.displayed_size(3, 2);
        }
        assert!(DisplayMatrix::from_side_data(&[0u8; 10]).is_none());
    }
}
