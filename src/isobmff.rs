//! The few ISO-BMFF (.mp4, .mov, .m4a) boxes that place a track on the movie's timeline: the movie
//! and media timescales, a track's edit list (`elst`) and, for video, its sample times (`stts`,
//! `ctts`), which give every frame's exact presentation time (a phone's variable frame rate
//! included).
//!
//! Why: symphonia applies neither the edit list nor the AAC encoder priming (BUILD-NOTES), so an
//! AAC track decoded by it starts early by the priming (typically 1024 or 2112 samples). The edit
//! list states that delay exactly: its first non-empty edit's `media_time` is the first sample
//! presented at movie time 0, and leading empty edits delay the track.

/// One entry of an edit list.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edit {
    /// Duration of the edit in movie timescale units.
    pub segment_duration: u64,
    /// Start of the edit in media timescale units; −1 for an empty edit.
    pub media_time: i64,
}

/// Timing of the first audio track of a movie.
#[derive(Debug, Clone, PartialEq)]
pub struct AudioTiming {
    pub movie_timescale: u32,
    pub media_timescale: u32,
    pub edits: Vec<Edit>,
}

impl AudioTiming {
    /// Movie time (s) at which media time `media_s` is presented: leading empty edits delay the
    /// track; the first non-empty edit starts at its `media_time`.
    pub fn presentation_offset_s(&self) -> f64 {
        let mut empty = 0u64;
        for e in &self.edits {
            if e.media_time < 0 {
                empty += e.segment_duration;
            } else {
                return empty as f64 / self.movie_timescale.max(1) as f64
                    - e.media_time as f64 / self.media_timescale.max(1) as f64;
            }
        }
        empty as f64 / self.movie_timescale.max(1) as f64
    }
}

fn be_u32(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_be_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

fn be_u64(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_be_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

/// The child boxes of `data` as (type, body).
fn boxes(data: &[u8]) -> Vec<([u8; 4], &[u8])> {
    let mut out = Vec::new();
    let mut at = 0usize;
    while at + 8 <= data.len() {
        let Some(size32) = be_u32(data, at) else {
            break;
        };
        let kind: [u8; 4] = data[at + 4..at + 8].try_into().unwrap_or([0; 4]);
        let (header, size) = match size32 {
            1 => match be_u64(data, at + 8) {
                Some(s) => (16usize, s as usize),
                None => break,
            },
            0 => (8, data.len() - at),
            s => (8, s as usize),
        };
        if size < header || at.checked_add(size).is_none_or(|end| end > data.len()) {
            break;
        }
        out.push((kind, &data[at + header..at + size]));
        at += size;
    }
    out
}

fn child<'a>(data: &'a [u8], kind: &[u8; 4]) -> Option<&'a [u8]> {
    boxes(data)
        .into_iter()
        .find(|(k, _)| k == kind)
        .map(|(_, b)| b)
}

/// The timescale of an `mvhd` or `mdhd` body (version 0 or 1).
fn timescale(body: &[u8]) -> Option<u32> {
    match body.first()? {
        0 => be_u32(body, 12),
        1 => be_u32(body, 20),
        _ => None,
    }
}

fn parse_elst(body: &[u8]) -> Option<Vec<Edit>> {
    let version = *body.first()?;
    let count = be_u32(body, 4)? as usize;
    let entry = if version == 1 { 20 } else { 12 };
    let mut edits = Vec::with_capacity(count.min(64));
    for i in 0..count.min(1024) {
        let at = 8 + i * entry;
        let (dur, mt) = if version == 1 {
            (be_u64(body, at)?, be_u64(body, at + 8)? as i64)
        } else {
            (
                be_u32(body, at)? as u64,
                be_u32(body, at + 4)? as i32 as i64,
            )
        };
        edits.push(Edit {
            segment_duration: dur,
            media_time: mt,
        });
    }
    Some(edits)
}

/// Reads the timing of the first sound track (`hdlr` = `soun`) of an ISO-BMFF file's bytes.
/// None when the bytes are not ISO-BMFF or hold no sound track. A track without an edit list
/// gets an empty list (presented from media time 0 at movie time 0).
pub fn audio_timing(file: &[u8]) -> Option<AudioTiming> {
    track_timing(file, b"soun").map(|(t, _)| t)
}

/// The timing of the first track with handler `handler` and its `stbl` box.
fn track_timing<'a>(file: &'a [u8], handler: &[u8; 4]) -> Option<(AudioTiming, Option<&'a [u8]>)> {
    let moov = child(file, b"moov")?;
    let movie_timescale = timescale(child(moov, b"mvhd")?)?;
    for (kind, trak) in boxes(moov) {
        if &kind != b"trak" {
            continue;
        }
        let Some(mdia) = child(trak, b"mdia") else {
            continue;
        };
        let matches = child(mdia, b"hdlr").and_then(|h| h.get(8..12)) == Some(handler.as_slice());
        if !matches {
            continue;
        }
        let media_timescale = child(mdia, b"mdhd").and_then(timescale)?;
        let edits = child(trak, b"edts")
            .and_then(|e| child(e, b"elst"))
            .and_then(parse_elst)
            .unwrap_or_default();
        let stbl = child(mdia, b"minf").and_then(|m| child(m, b"stbl"));
        return Some((
            AudioTiming {
                movie_timescale,
                media_timescale,
                edits,
            },
            stbl,
        ));
    }
    None
}

/// Reads `moov` of an ISO-BMFF file (walking the top-level boxes; a video's media data is never
/// loaded) and returns it wrapped as a box, ready for [`audio_timing`].
pub fn read_moov(path: &std::path::Path) -> Option<Vec<u8>> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = std::fs::File::open(path).ok()?;
    let len = f.metadata().ok()?.len();
    let mut at = 0u64;
    while at + 8 <= len {
        f.seek(SeekFrom::Start(at)).ok()?;
        let mut h = [0u8; 16];
        f.read_exact(&mut h[..8]).ok()?;
        let size32 = u32::from_be_bytes(h[0..4].try_into().ok()?);
        let (header, size) = match size32 {
            1 => {
                f.read_exact(&mut h[8..16]).ok()?;
                (16u64, u64::from_be_bytes(h[8..16].try_into().ok()?))
            }
            0 => (8, len - at),
            s => (8, s as u64),
        };
        if size < header {
            return None;
        }
        if &h[4..8] == b"moov" {
            // A movie header larger than this is not a phone's: refuse rather than allocate.
            if size > 256 << 20 {
                return None;
            }
            let mut body = vec![0u8; (size - header) as usize];
            f.read_exact(&mut body).ok()?;
            let mut wrapped = (body.len() as u32 + 8).to_be_bytes().to_vec();
            wrapped.extend_from_slice(b"moov");
            wrapped.extend_from_slice(&body);
            return Some(wrapped);
        }
        at = at.checked_add(size)?;
    }
    None
}

/// True for a file that starts as ISO-BMFF (an `ftyp` box, or `wide`/`mdat`/`free` as older
/// QuickTime .mov files do) but has no `moov` among its top-level boxes: a recording cut short
/// before the camera wrote its index at the end, which no decoder can open.
pub fn lacks_movie_box(path: &std::path::Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 8];
    let read = std::fs::File::open(path).and_then(|mut f| f.read_exact(&mut head));
    let starts_as_mp4 = read.is_ok()
        && [b"ftyp", b"wide", b"mdat", b"free"].contains(&&[head[4], head[5], head[6], head[7]]);
    starts_as_mp4 && read_moov(path).is_none()
}

/// The audio timing of an ISO-BMFF file, read from its `moov` only.
pub fn audio_timing_of_file(path: &std::path::Path) -> Option<AudioTiming> {
    audio_timing(&read_moov(path)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bx(kind: &[u8; 4], body: &[u8]) -> Vec<u8> {
        let mut v = ((body.len() + 8) as u32).to_be_bytes().to_vec();
        v.extend_from_slice(kind);
        v.extend_from_slice(body);
        v
    }

    fn movie(edits: &[(u32, i32)]) -> Vec<u8> {
        let mut mvhd = vec![0u8; 100];
        mvhd[12..16].copy_from_slice(&1000u32.to_be_bytes());
        let mut mdhd = vec![0u8; 24];
        mdhd[12..16].copy_from_slice(&48000u32.to_be_bytes());
        let mut hdlr = vec![0u8; 24];
        hdlr[8..12].copy_from_slice(b"soun");
        let mut elst = vec![0u8; 8];
        elst[4..8].copy_from_slice(&(edits.len() as u32).to_be_bytes());
        for &(d, m) in edits {
            elst.extend_from_slice(&d.to_be_bytes());
            elst.extend_from_slice(&m.to_be_bytes());
            elst.extend_from_slice(&0x0001_0000u32.to_be_bytes());
        }
        let mdia = [bx(b"mdhd", &mdhd), bx(b"hdlr", &hdlr)].concat();
        let trak = [
            bx(b"tkhd", &[0; 84]),
            bx(b"edts", &bx(b"elst", &elst)),
            bx(b"mdia", &mdia),
        ]
        .concat();
        let moov = [bx(b"mvhd", &mvhd), bx(b"trak", &trak)].concat();
        [bx(b"ftyp", b"isom\0\0\0\0"), bx(b"moov", &moov)].concat()
    }

    #[test]
    fn priming_edit_moves_the_track_earlier() {
        // ffmpeg's AAC in .mp4: one edit starting at media time 1024 (the encoder priming).
        let t = audio_timing(&movie(&[(2000, 1024)])).unwrap();
        assert_eq!(t.media_timescale, 48000);
        assert!((t.presentation_offset_s() + 1024.0 / 48000.0).abs() < 1e-15);
    }

    #[test]
    fn empty_edit_delays_the_track() {
        let t = audio_timing(&movie(&[(500, -1), (2000, 2112)])).unwrap();
        assert!((t.presentation_offset_s() - (0.5 - 2112.0 / 48000.0)).abs() < 1e-15);
    }

    #[test]
    fn garbage_gives_none_and_never_panics() {
        assert!(audio_timing(b"RIFF....WAVEfmt ").is_none());
        assert!(audio_timing(&[]).is_none());
        let mut m = movie(&[(2000, 1024)]);
        m.truncate(m.len() - 30);
        let _ = audio_timing(&m);
        let mut weird = movie(&[(2000, 1024)]);
        weird[0..4].copy_from_slice(&u32::MAX.to_be_bytes());
        let _ = audio_timing(&weird);
    }

    #[test]
    fn a_movie_file_without_its_index_is_told_apart() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, parts: &[Vec<u8>]| {
            let p = dir.path().join(name);
            std::fs::write(&p, parts.concat()).unwrap();
            p
        };
        let ftyp = bx(b"ftyp", b"isom\0\0\x02\0isomiso2");
        // The media data, and the index that a phone writes after it, cut off.
        let mdat = bx(b"mdat", &[7u8; 500]);
        let cut = write("cut.mp4", &[ftyp.clone(), mdat[..300].to_vec()]);
        assert!(lacks_movie_box(&cut));
        let quicktime = write("old.mov", &[bx(b"wide", b""), mdat.clone()]);
        assert!(lacks_movie_box(&quicktime));
        let whole = write("whole.mp4", &[ftyp, mdat, movie(&[(2000, 1024)])]);
        assert!(!lacks_movie_box(&whole));
        // Not a movie file at all, or too short to tell.
        assert!(!lacks_movie_box(&write(
            "notes.mp4",
            &[b"RIFF....WAVEfmt ".to_vec()]
        )));
        assert!(!lacks_movie_box(&write("tiny.mp4", &[b"ftyp".to_vec()])));
    }
}
