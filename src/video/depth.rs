//! Frames of more than 8 bits a sample narrowed to 8-bit planes of the same subsampling, as they
//! are decoded: an iPhone records HDR video as 10-bit HEVC by default, and the tracker works in
//! 8-bit BGR anyway. The 8-bit planar path has what deep frames lacked: the luma plane that a
//! hand-held camera's motion is measured on (a 10-bit hand-held clip was tracked as if the
//! camera stood still), the background's median taken in the planes, the repeat test on
//! sampled plane rows, and swscale's fast YUV → BGR conversion (its 10-bit path took 3 ms a
//! 720p frame, more than the decoding).

use ff::ffi;
use ffmpeg_next as ff;

/// Rows of little-endian samples of `depth` bits (9–16, two bytes each) narrowed to 8 bits by
/// rounding: `width` samples of each of `rows` rows of `src` (rows `src_stride` bytes apart)
/// into `dst` (rows `dst_stride` bytes apart). A sample beyond `depth` bits (a damaged frame)
/// comes out as 255. Rows or strides that do not fit their slices stop the copy there.
pub fn narrow_rows(
    src: &[u8],
    src_stride: usize,
    dst: &mut [u8],
    dst_stride: usize,
    width: usize,
    rows: usize,
    depth: u32,
) {
    if !(9..=16).contains(&depth) {
        return;
    }
    let shift = depth - 8;
    let half = 1u32 << (shift - 1);
    for r in 0..rows {
        let (Some(from), Some(to)) = (
            src.get(r * src_stride..r * src_stride + 2 * width),
            dst.get_mut(r * dst_stride..r * dst_stride + width),
        ) else {
            return;
        };
        for (o, s) in to.iter_mut().zip(from.chunks_exact(2)) {
            let v = u16::from_le_bytes([s[0], s[1]]) as u32;
            *o = ((v + half) >> shift).min(255) as u8;
        }
    }
}

/// The 8-bit planar YUV format of chroma subsampling (log2 across, log2 down).
fn eight_bit_format(subsampling: (u8, u8)) -> Option<ffi::AVPixelFormat> {
    use ffi::AVPixelFormat::*;
    Some(match subsampling {
        (1, 1) => AV_PIX_FMT_YUV420P,
        (1, 0) => AV_PIX_FMT_YUV422P,
        (0, 0) => AV_PIX_FMT_YUV444P,
        (0, 1) => AV_PIX_FMT_YUV440P,
        (2, 0) => AV_PIX_FMT_YUV411P,
        (2, 2) => AV_PIX_FMT_YUV410P,
        _ => return None,
    })
}

/// `frame` with 8-bit planes when it is planar YUV of 9 to 16 bits a sample in little-endian
/// planes of their own (yuv420p10le and its kin; an alpha plane is left out); as it is
/// otherwise, and when the narrowing cannot be made.
pub fn narrowed(frame: ff::frame::Video) -> ff::frame::Video {
    unsafe { narrow(&frame) }.unwrap_or(frame)
}

/// # Safety
/// `frame` must be a decoded frame (its planes as its format and size say).
unsafe fn narrow(frame: &ff::frame::Video) -> Option<ff::frame::Video> {
    let f = frame.as_ptr();
    let (w, h) = ((*f).width, (*f).height);
    if w <= 0 || h <= 0 {
        return None;
    }
    let desc =
        ffi::av_pix_fmt_desc_get(std::mem::transmute::<i32, ffi::AVPixelFormat>((*f).format));
    if desc.is_null() {
        return None;
    }
    let big_endian_or_float = (ffi::AV_PIX_FMT_FLAG_BE | ffi::AV_PIX_FMT_FLAG_FLOAT) as u64;
    if !super::bgr::planar_yuv(&*desc) || (*desc).flags as u64 & big_endian_or_float != 0 {
        return None;
    }
    let comps = [(*desc).comp[0], (*desc).comp[1], (*desc).comp[2]];
    let depth = comps[0].depth as u32;
    let deep = comps.iter().enumerate().all(|(c, comp)| {
        comp.plane as usize == c && comp.step == 2 && comp.shift == 0 && comp.depth as u32 == depth
    });
    if !deep || !(9..=16).contains(&depth) {
        return None;
    }
    let (sw, sh) = ((*desc).log2_chroma_w, (*desc).log2_chroma_h);
    let format = eight_bit_format((sw, sh))?;
    let mut out = ff::frame::Video::new(format.into(), w as u32, h as u32);
    let o = out.as_mut_ptr();
    if (*o).data[0].is_null() || ffi::av_frame_copy_props(o, f) < 0 {
        return None;
    }
    for p in 0..3 {
        let (pw, ph) = if p == 0 {
            (w as usize, h as usize)
        } else {
            (
                (w as usize).div_ceil(1 << sw),
                (h as usize).div_ceil(1 << sh),
            )
        };
        let (from, to) = ((*f).data[p], (*o).data[p]);
        let (from_stride, to_stride) = ((*f).linesize[p], (*o).linesize[p]);
        if from.is_null() || to.is_null() || from_stride <= 0 || to_stride <= 0 {
            return None;
        }
        let (from_stride, to_stride) = (from_stride as usize, to_stride as usize);
        let src = std::slice::from_raw_parts(from, from_stride * (ph - 1) + 2 * pw);
        let dst = std::slice::from_raw_parts_mut(to, to_stride * (ph - 1) + pw);
        narrow_rows(src, from_stride, dst, to_stride, pw, ph, depth);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn le(v: &[u16]) -> Vec<u8> {
        v.iter().flat_map(|s| s.to_le_bytes()).collect()
    }

    #[test]
    fn ten_bit_samples_round_to_the_nearest_eight_bit_level() {
        // Video-range 10-bit black and white (64, 940) are 8-bit 16 and 235; 2 below a level
        // rounds up to it, 3 below to the one before.
        let src = le(&[64, 940, 0, 1023, 1021, 1022, 65, 66]);
        let mut dst = [0u8; 8];
        narrow_rows(&src, 16, &mut dst, 8, 8, 1, 10);
        assert_eq!(dst, [16, 235, 0, 255, 255, 255, 16, 17]);
        // 12 bits; and a sample past its depth (damage) saturates.
        let src = le(&[4095, 2048, 8, 7, 65535]);
        let mut dst = [0u8; 5];
        narrow_rows(&src, 10, &mut dst, 5, 5, 1, 12);
        assert_eq!(dst, [255, 128, 1, 0, 255]);
    }

    #[test]
    fn strides_are_kept_and_short_slices_stop_the_copy() {
        // Two rows of three samples, each row padded to 8 bytes in and 4 out.
        let mut src = le(&[100, 200, 300, 0]);
        src.extend(le(&[400, 500, 600, 0]));
        let mut dst = [9u8; 8];
        narrow_rows(&src, 8, &mut dst, 4, 3, 2, 10);
        assert_eq!(dst, [25, 50, 75, 9, 100, 125, 150, 9]);
        // A third row asked for that the slices do not hold: the first two are made.
        let mut dst = [9u8; 8];
        narrow_rows(&src, 8, &mut dst, 4, 3, 3, 10);
        assert_eq!(dst[..7], [25, 50, 75, 9, 100, 125, 150]);
        // Not a depth to narrow: nothing.
        let mut dst = [9u8; 8];
        narrow_rows(&src, 8, &mut dst, 4, 3, 2, 8);
        assert_eq!(dst, [9; 8]);
    }
}
