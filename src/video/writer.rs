//! Writing BGR frames to an H.264 video through libav (the renderer's output).
//!
//! libx264 with its own defaults (CRF 23, preset medium), 4:2:0, constant frame rate: what
//! OpenCV's `VideoWriter` wrote with fourcc `avc1`, without linking OpenCV's videoio (and the
//! GStreamer, GDAL and DICOM libraries it pulls in, a tenth of a second of every start-up).

use super::{fail, init};
use crate::error::{Error, Result};
use ffmpeg_next as ff;
use std::path::{Path, PathBuf};

/// Writes BGR frames to a video file, H.264 in the container the extension names.
pub struct VideoWriter {
    output: ff::format::context::Output,
    encoder: ff::encoder::Video,
    scaler: ff::software::scaling::Context,
    bgr: ff::frame::Video,
    yuv: ff::frame::Video,
    /// The encoder's time base (one frame interval) and the stream's (the muxer's choice).
    frame_tb: ff::Rational,
    stream_tb: ff::Rational,
    next_pts: i64,
    path: PathBuf,
}

impl VideoWriter {
    /// Creates a writer of `width`×`height` frames (both even, as 4:2:0 needs) at `fps`.
    pub fn create(path: &Path, fps: f64, width: usize, height: usize) -> Result<Self> {
        init();
        let lav = |e: ff::Error| fail(path, format!("libav: {e}"));
        if width % 2 == 1 || height % 2 == 1 || width == 0 || height == 0 {
            return Err(fail(
                path,
                format!("H.264 4:2:0 needs an even frame size, not {width}×{height}"),
            ));
        }
        if !(fps.is_finite() && fps > 0.0) {
            return Err(fail(
                path,
                format!("a frame rate must be positive, not {fps}"),
            ));
        }
        // ffmpeg-next hands libav the path as UTF-8 (and panics on any other).
        if path.to_str().is_none() {
            return Err(fail(
                path,
                "libav writes only to a path that is UTF-8 text: choose a folder and name in UTF-8",
            ));
        }
        let mut output = ff::format::output(&path).map_err(lav)?;
        let codec = ff::encoder::find_by_name("libx264")
            .or_else(|| ff::encoder::find(ff::codec::Id::H264))
            .ok_or_else(|| fail(path, "this FFmpeg has no H.264 encoder (install libx264)"))?;
        let global_header = output
            .format()
            .flags()
            .contains(ff::format::Flags::GLOBAL_HEADER);
        let rate = ff::Rational::from(fps);
        let frame_tb = rate.invert();
        let mut setup = ff::codec::context::Context::new_with_codec(codec)
            .encoder()
            .video()
            .map_err(lav)?;
        setup.set_width(width as u32);
        setup.set_height(height as u32);
        setup.set_format(ff::format::Pixel::YUV420P);
        setup.set_time_base(frame_tb);
        setup.set_frame_rate(Some(rate));
        if global_header {
            setup.set_flags(ff::codec::Flags::GLOBAL_HEADER);
        }
        let encoder = setup.open_as(codec).map_err(lav)?;
        let mut stream = output.add_stream(codec).map_err(lav)?;
        stream.set_parameters(&encoder);
        stream.set_time_base(frame_tb);
        stream.set_rate(rate);
        stream.set_avg_frame_rate(rate);
        output.write_header().map_err(lav)?;
        let stream_tb = output.stream(0).map(|s| s.time_base()).unwrap_or(frame_tb);
        let (w, h) = (width as u32, height as u32);
        let scaler = ff::software::scaling::Context::get(
            ff::format::Pixel::BGR24,
            w,
            h,
            ff::format::Pixel::YUV420P,
            w,
            h,
            ff::software::scaling::Flags::BICUBIC,
        )
        .map_err(lav)?;
        Ok(VideoWriter {
            output,
            encoder,
            scaler,
            bgr: ff::frame::Video::new(ff::format::Pixel::BGR24, w, h),
            yuv: ff::frame::Video::new(ff::format::Pixel::YUV420P, w, h),
            frame_tb,
            stream_tb,
            next_pts: 0,
            path: path.to_path_buf(),
        })
    }

    /// Appends one BGR frame of the writer's size (rows packed, 3 bytes a pixel).
    pub fn write(&mut self, bgr: &[u8]) -> Result<()> {
        let (w, h) = (self.bgr.width() as usize, self.bgr.height() as usize);
        if bgr.len() != w * h * 3 {
            return Err(fail(&self.path, "a frame of the wrong size"));
        }
        let stride = self.bgr.stride(0);
        let plane = self.bgr.data_mut(0);
        for (row, src) in bgr.chunks_exact(w * 3).enumerate() {
            plane[row * stride..row * stride + w * 3].copy_from_slice(src);
        }
        self.scaler
            .run(&self.bgr, &mut self.yuv)
            .map_err(|e| self.lav(e))?;
        self.yuv.set_pts(Some(self.next_pts));
        self.next_pts += 1;
        self.encoder
            .send_frame(&self.yuv)
            .map_err(|e| self.lav(e))?;
        self.write_packets()
    }

    /// Flushes the encoder and finishes the file.
    pub fn finish(mut self) -> Result<()> {
        self.encoder.send_eof().map_err(|e| self.lav(e))?;
        self.write_packets()?;
        self.output.write_trailer().map_err(|e| self.lav(e))
    }

    /// Muxes every packet the encoder has ready.
    fn write_packets(&mut self) -> Result<()> {
        let mut packet = ff::Packet::empty();
        while self.encoder.receive_packet(&mut packet).is_ok() {
            packet.set_stream(0);
            packet.rescale_ts(self.frame_tb, self.stream_tb);
            packet
                .write_interleaved(&mut self.output)
                .map_err(|e| self.lav(e))?;
        }
        Ok(())
    }

    fn lav(&self, e: ff::Error) -> Error {
        fail(&self.path, format!("libav: {e}"))
    }
}
