//! Writing BGR frames to a video file with OpenCV (the renderer's output).

use super::fail;
use crate::error::{Error, Result};
use opencv::core::Mat;
use opencv::videoio;
use std::path::{Path, PathBuf};

fn cv(path: &Path) -> impl Fn(opencv::Error) -> Error + '_ {
    move |e| fail(path, format!("OpenCV: {}", e.message))
}

/// Writes BGR frames to a video file (H.264 in .mp4 by default).
pub struct VideoWriter {
    writer: videoio::VideoWriter,
    mat: Mat,
    path: PathBuf,
}

impl VideoWriter {
    /// Creates a writer; `fourcc` like "avc1" (H.264), "mp4v", "MJPG".
    pub fn create(
        path: &Path,
        fourcc: &str,
        fps: f64,
        width: usize,
        height: usize,
    ) -> Result<Self> {
        let c: Vec<char> = fourcc.chars().collect();
        if c.len() != 4 {
            return Err(fail(
                path,
                format!("a fourcc has four characters, not '{fourcc}'"),
            ));
        }
        let code = videoio::VideoWriter::fourcc(c[0], c[1], c[2], c[3]).map_err(cv(path))?;
        let size = opencv::core::Size::new(width as i32, height as i32);
        let writer =
            videoio::VideoWriter::new(path.to_string_lossy().into_owned(), code, fps, size, true)
                .map_err(cv(path))?;
        if !opencv::prelude::VideoWriterTraitConst::is_opened(&writer).map_err(cv(path))? {
            return Err(fail(path, format!("cannot write a {fourcc} video here")));
        }
        let mat = Mat::new_rows_cols_with_default(
            height as i32,
            width as i32,
            opencv::core::CV_8UC3,
            opencv::core::Scalar::all(0.0),
        )
        .map_err(cv(path))?;
        Ok(VideoWriter {
            writer,
            mat,
            path: path.to_path_buf(),
        })
    }

    /// Appends one BGR frame of the writer's size.
    pub fn write(&mut self, bgr: &[u8]) -> Result<()> {
        let path = self.path.clone();
        let dst =
            opencv::prelude::MatTraitManual::data_bytes_mut(&mut self.mat).map_err(cv(&path))?;
        if dst.len() != bgr.len() {
            return Err(fail(&path, "a frame of the wrong size"));
        }
        dst.copy_from_slice(bgr);
        opencv::prelude::VideoWriterTrait::write(&mut self.writer, &self.mat).map_err(cv(&path))
    }

    /// Finishes the file.
    pub fn finish(mut self) -> Result<()> {
        let path = self.path.clone();
        opencv::prelude::VideoWriterTrait::release(&mut self.writer).map_err(cv(&path))
    }
}
