//! A decoded frame (any pixel format FFmpeg decodes to) converted to packed BGR by libswscale, in
//! bands of rows made only when asked for: the tracker looks at a window of each frame, and the
//! conversion of whole frames was most of the cost of reading a video (issue 11: 1.75× the
//! decoding alone on a 720p clip).
//!
//! A band of a planar or semi-planar YUV frame is converted as a small picture of its own (its
//! planes' pointers moved to the band's first row): swscale's unscaled YUV → RGB conversion is
//! pointwise per chroma row, so the bands give the same bytes as the whole frame (a test checks).
//! Other formats (RGB, palettes, hardware frames) are converted whole.

use ffmpeg_next::ffi;
use std::os::raw::c_int;

/// Rows per band (a multiple of every chroma subsampling's row count, 1, 2 or 4).
pub const BAND_ROWS: usize = 16;

/// Swscale contexts for one source format and size: one for a full band, one for the last.
pub struct ToBgr {
    key: (i32, i32, i32, bool),
    full_band: *mut ffi::SwsContext,
    last_band: *mut ffi::SwsContext,
    /// A band of two rows, for rows sampled apart (a search's grid); null when not banded with
    /// chroma of one or two rows.
    row_pair: *mut ffi::SwsContext,
    band_rows: usize,
    /// log2 of the chroma planes' vertical subsampling; None when the format is not banded.
    chroma_shift: Option<u8>,
    /// The chroma subsampling (log2 across, down) when the frame is 8-bit YUV in three planes
    /// (the repeat test reads the planes).
    yuv8: Option<(u8, u8)>,
}

// The contexts are only used from the thread that owns the reader.
unsafe impl Send for ToBgr {}

impl ToBgr {
    pub fn new() -> ToBgr {
        ToBgr {
            key: (-1, 0, 0, false),
            full_band: std::ptr::null_mut(),
            last_band: std::ptr::null_mut(),
            row_pair: std::ptr::null_mut(),
            band_rows: BAND_ROWS,
            chroma_shift: None,
            yuv8: None,
        }
    }

    /// Makes the contexts for `src`'s format and size; false when swscale cannot convert it.
    ///
    /// # Safety
    /// `src` must point to a valid decoded video frame.
    pub unsafe fn prepare(&mut self, src: *const ffi::AVFrame) -> bool {
        let (fmt, w, h) = ((*src).format, (*src).width, (*src).height);
        let full_range = (*src).color_range == ffi::AVColorRange::AVCOL_RANGE_JPEG;
        if w <= 0 || h <= 0 {
            return false;
        }
        if self.key == (fmt, w, h, full_range) && !self.full_band.is_null() {
            return true;
        }
        self.release();
        let desc = ffi::av_pix_fmt_desc_get(std::mem::transmute::<i32, ffi::AVPixelFormat>(fmt));
        if desc.is_null() {
            return false;
        }
        let yuv = planar_yuv(&*desc);
        self.chroma_shift = (yuv && (*desc).log2_chroma_h <= 2).then_some((*desc).log2_chroma_h);
        let one_byte_planes = (0..3).all(|c| {
            let comp = (*desc).comp[c];
            comp.plane as usize == c && comp.step == 1 && comp.depth == 8
        });
        self.yuv8 =
            (yuv && one_byte_planes).then_some(((*desc).log2_chroma_w, (*desc).log2_chroma_h));
        self.band_rows = if self.chroma_shift.is_some() {
            BAND_ROWS
        } else {
            h as usize
        };
        let band = self.band_rows.min(h as usize);
        let last = h as usize % band;
        self.full_band = make_context(fmt, w, band as i32, full_range);
        if last > 0 {
            self.last_band = make_context(fmt, w, last as i32, full_range);
        }
        if self.chroma_shift.is_some_and(|s| s <= 1) && h as usize > band {
            self.row_pair = make_context(fmt, w, 2, full_range);
        }
        if self.full_band.is_null() || (last > 0 && self.last_band.is_null()) {
            self.release();
            return false;
        }
        self.key = (fmt, w, h, full_range);
        true
    }

    /// The number of bands of a frame of height `h` (after [`ToBgr::prepare`]).
    pub fn bands(&self, h: usize) -> usize {
        h.div_ceil(self.band_rows)
    }

    pub fn band_rows(&self) -> usize {
        self.band_rows
    }

    /// Whether [`ToBgr::convert_pair`] converts a pair of rows on its own (the frame is banded,
    /// its chroma of one or two rows).
    pub fn converts_pairs_alone(&self) -> bool {
        !self.row_pair.is_null()
    }

    /// The chroma subsampling (log2 across, down) when the frame is 8-bit YUV in three planes.
    pub fn yuv8_subsampling(&self) -> Option<(u8, u8)> {
        self.yuv8
    }

    /// Converts band `k` of `src` into its rows of `dst` (packed BGR, `w * 3` bytes a row).
    ///
    /// # Safety
    /// `src` must be the valid frame [`ToBgr::prepare`] was last called with, and `dst` must
    /// hold the whole frame.
    pub unsafe fn convert_band(&mut self, src: *const ffi::AVFrame, k: usize, dst: &mut [u8]) {
        let (w, h) = ((*src).width as usize, (*src).height as usize);
        let y0 = k * self.band_rows;
        if y0 >= h || dst.len() < w * h * 3 {
            return;
        }
        let rows = self.band_rows.min(h - y0);
        let ctx = if rows == self.band_rows.min(h) {
            self.full_band
        } else {
            self.last_band
        };
        self.convert(ctx, src, y0, rows, dst);
    }

    /// Converts rows `y0` and `y0 + 1` of `src` (`y0` even, in a whole band) alone into theirs of
    /// `dst`, as their band would: swscale's unscaled YUV → RGB conversion is pointwise per pair
    /// of rows and their chroma row (for an even number of rows: one alone takes its general
    /// path, which rounds otherwise). Nothing when [`ToBgr::converts_pairs_alone`] is false.
    ///
    /// # Safety
    /// As [`ToBgr::convert_band`].
    pub unsafe fn convert_pair(&mut self, src: *const ffi::AVFrame, y0: usize, dst: &mut [u8]) {
        let (w, h) = ((*src).width as usize, (*src).height as usize);
        let whole_bands = h / self.band_rows * self.band_rows;
        if self.row_pair.is_null() || y0 % 2 == 1 || y0 + 2 > whole_bands || dst.len() < w * h * 3 {
            return;
        }
        self.convert(self.row_pair, src, y0, 2, dst);
    }

    /// Rows `y0..y0 + rows` of `src` into theirs of `dst` by `ctx` (made for `rows` rows).
    unsafe fn convert(
        &self,
        ctx: *mut ffi::SwsContext,
        src: *const ffi::AVFrame,
        y0: usize,
        rows: usize,
        dst: &mut [u8],
    ) {
        let w = (*src).width as usize;
        let mut planes: [*const u8; 4] = [std::ptr::null(); 4];
        let mut strides: [c_int; 4] = [0; 4];
        for p in 0..4 {
            let data = (*src).data[p];
            strides[p] = (*src).linesize[p];
            if data.is_null() {
                continue;
            }
            // Chroma planes (1, 2) of a planar YUV frame have fewer rows; luma and alpha do not.
            let row = match (p, self.chroma_shift) {
                (1 | 2, Some(s)) => y0 >> s,
                _ => y0,
            };
            planes[p] = data.offset(row as isize * strides[p] as isize);
        }
        let out: [*mut u8; 4] = [
            dst.as_mut_ptr().add(y0 * w * 3),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
        ];
        let out_strides: [c_int; 4] = [(w * 3) as c_int, 0, 0, 0];
        ffi::sws_scale(
            ctx,
            planes.as_ptr(),
            strides.as_ptr(),
            0,
            rows as c_int,
            out.as_ptr(),
            out_strides.as_ptr(),
        );
    }

    fn release(&mut self) {
        unsafe {
            for ctx in [&mut self.full_band, &mut self.last_band, &mut self.row_pair] {
                if !ctx.is_null() {
                    ffi::sws_freeContext(*ctx);
                    *ctx = std::ptr::null_mut();
                }
            }
        }
        self.key = (-1, 0, 0, false);
    }
}

impl Drop for ToBgr {
    fn drop(&mut self) {
        self.release();
    }
}

/// Whether a pixel format is YUV (or grey with chroma) in planes: not RGB, a palette, bits or a
/// hardware surface, with three components or more.
pub fn planar_yuv(desc: &ffi::AVPixFmtDescriptor) -> bool {
    let flags = desc.flags;
    let not_yuv = (ffi::AV_PIX_FMT_FLAG_RGB
        | ffi::AV_PIX_FMT_FLAG_PAL
        | ffi::AV_PIX_FMT_FLAG_BITSTREAM
        | ffi::AV_PIX_FMT_FLAG_HWACCEL) as u64;
    flags & not_yuv == 0
        && desc.nb_components >= 3
        && flags & ffi::AV_PIX_FMT_FLAG_PLANAR as u64 != 0
}

/// A context for `fmt` at `w × h` to BGR24 of the same size. The conversion is FFmpeg's default
/// (bicubic flags, BT.601 coefficients), as `ffmpeg -pix_fmt bgr24` renders a frame.
unsafe fn make_context(fmt: i32, w: i32, h: i32, full_range: bool) -> *mut ffi::SwsContext {
    let ctx = ffi::sws_getContext(
        w,
        h,
        std::mem::transmute::<i32, ffi::AVPixelFormat>(fmt),
        w,
        h,
        ffi::AVPixelFormat::AV_PIX_FMT_BGR24,
        ffi::SWS_BICUBIC as c_int,
        std::ptr::null_mut(),
        std::ptr::null_mut(),
        std::ptr::null(),
    );
    if ctx.is_null() || !full_range {
        return ctx;
    }
    // Full-range (JPEG) YUV: swscale's default is the video range.
    let mut inv: *mut c_int = std::ptr::null_mut();
    let mut table: *mut c_int = std::ptr::null_mut();
    let (mut src_range, mut dst_range, mut b, mut c, mut s) = (0, 0, 0, 0, 0);
    if ffi::sws_getColorspaceDetails(
        ctx,
        &mut inv,
        &mut src_range,
        &mut table,
        &mut dst_range,
        &mut b,
        &mut c,
        &mut s,
    ) >= 0
    {
        ffi::sws_setColorspaceDetails(ctx, inv, 1, table, dst_range, b, c, s);
    }
    ctx
}
