//! A picture moved and turned as a camera's pose shows it, by OpenCV's `warpAffine`: the
//! per-pixel kernel the tracker runs on the rows it reads of every frame of a hand-held clip
//! whose camera rolls (its vector code and threads do in about 1 ms what a scalar loop does in
//! 8 ms at 720p).

use crate::track::pose::CameraPose;
use opencv::core::{Mat, Scalar, Size, Vec3b, BORDER_REPLICATE};
use opencv::imgproc::{warp_affine, INTER_LINEAR, WARP_INVERSE_MAP};

/// `out` = `src` (BGR, `w` × `h`) as a camera at `pose` shows it: out(q) = src(P⁻¹(q)),
/// bilinear (OpenCV's weights are in 1/32 px), the nearest edge pixel outside.
pub fn move_bgr(
    src: &[u8],
    w: usize,
    h: usize,
    pose: &CameraPose,
    out: &mut [u8],
) -> opencv::Result<()> {
    move_rows(src, w, h, pose, 0..h, out)
}

/// [`move_bgr`] of the output rows `rows` alone: the band of `out` is warped on its own, with
/// the map's translation carried to the band's first row.
pub fn move_rows(
    src: &[u8],
    w: usize,
    h: usize,
    pose: &CameraPose,
    rows: std::ops::Range<usize>,
    out: &mut [u8],
) -> opencv::Result<()> {
    let (y0, y1) = (rows.start.min(h), rows.end.min(h));
    if y0 >= y1 {
        return Ok(());
    }
    let cols = w as i32;
    let from = Mat::new_rows_cols_with_bytes::<Vec3b>(h as i32, cols, src)?;
    let band = out
        .get_mut(3 * w * y0..3 * w * y1)
        .ok_or_else(|| opencv::Error::new(opencv::core::StsBadArg, "band outside the picture"))?;
    let n = (y1 - y0) as i32;
    let mut to = Mat::new_rows_cols_with_bytes_mut::<Vec3b>(n, cols, band)?;
    let mut m = source_map(pose);
    for r in &mut m {
        r[2] += r[1] * y0 as f64;
    }
    let map = Mat::from_slice_2d(&m)?;
    warp_affine(
        &from,
        &mut to,
        &map,
        Size::new(cols, n),
        INTER_LINEAR | WARP_INVERSE_MAP,
        BORDER_REPLICATE,
        Scalar::default(),
    )
}

/// The affine map from an output pixel's indices to its source point's, OpenCV's way (pixel
/// centres at whole indices): s = P⁻¹(q + ½) − ½, with P⁻¹(q) = Rq + t.
fn source_map(pose: &CameraPose) -> [[f64; 3]; 2] {
    let back = pose.inverse();
    let (sin, cos) = back.roll.sin_cos();
    // t = P⁻¹(0); the half-pixels add R·(½, ½) − (½, ½).
    let t = back.to_frame((0.0, 0.0));
    let half = |a: f64, b: f64| 0.5 * (a + b) - 0.5;
    [
        [cos, -sin, t.0 + half(cos, -sin)],
        [sin, cos, t.1 + half(sin, cos)],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth picture (a phone's: edges spread over pixels), as BGR.
    fn smooth(w: usize, h: usize) -> Vec<u8> {
        let mut out = Vec::with_capacity(3 * w * h);
        for y in 0..h {
            for x in 0..w {
                let (x, y) = (x as f64, y as f64);
                out.push((128.0 + 60.0 * (x / 7.0).sin() * (y / 9.0).cos()).round() as u8);
                out.push((100.0 + 0.8 * x + 0.5 * y).min(255.0).round() as u8);
                out.push((90.0 + 50.0 * ((x + y) / 11.0).sin()).round() as u8);
            }
        }
        out
    }

    #[test]
    fn opencvs_warp_is_the_poses_move_to_its_weights_resolution() {
        // Against the tracker's own move, in 1/256 px (tested against the move as stated): a
        // picture whose levels change by up to 9 a pixel differs by at most 9 × 2/64 of a level
        // between the two, and on average by far less.
        let (w, h) = (97, 61);
        let src = smooth(w, h);
        for (dx, dy, roll_deg) in [(0.0, 0.0, 0.7), (3.25, -1.5, -1.2), (-9.0, 4.4, 3.0)] {
            let pose = CameraPose {
                dx,
                dy,
                roll: f64::to_radians(roll_deg),
                ..CameraPose::still(w, h)
            };
            let mut ours = vec![0u8; src.len()];
            crate::track::background::turn_bgr(&src, w, h, &pose, &mut ours);
            let mut theirs = vec![0u8; src.len()];
            move_bgr(&src, w, h, &pose, &mut theirs).unwrap();
            let diffs: Vec<u8> = ours
                .iter()
                .zip(&theirs)
                .map(|(a, b)| a.abs_diff(*b))
                .collect();
            let worst = *diffs.iter().max().unwrap();
            let mean = diffs.iter().map(|d| *d as f64).sum::<f64>() / diffs.len() as f64;
            assert!(
                worst <= 1 && mean < 0.3,
                "{pose:?}: worst {worst}, mean {mean}"
            );
        }
    }
}
