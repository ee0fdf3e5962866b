//! What a recording says about its camera's timing: the sensor's readout (rolling shutter),
//! exposure and capture rate, and which camera it was (pure: the media layer hands over the
//! container's key–value tags and the first packets of its telemetry streams).
//!
//! Sources, each read only where the file states it (an absent tag stays `None`, never guessed):
//! - Apple QuickTime keys (`com.apple.quicktime.*`): make, model, software, and the AVFoundation
//!   key `com.apple.quicktime.camera.framereadouttimeinmicroseconds` where the app wrote it;
//! - Android: `com.android.capture.fps` (a slow-motion clip's true capture rate),
//!   `com.android.manufacturer`, `com.android.model`, `com.android.version`;
//! - GoPro GPMF (`gpmd` stream): `SROT`, the sensor readout time in ms (KLV, type `f`);
//! - Google CAMM (`camm` stream): packet type 1, pixel exposure time and rolling-shutter skew
//!   (ns, i32 little-endian).

use serde::Serialize;

/// The camera-timing and identity tags of a recording.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct CameraTags {
    pub make: Option<String>,
    pub model: Option<String>,
    pub software: Option<String>,
    /// Full-frame sensor readout (ms) and where it was stated (`apple`, `gpmf`, `camm`).
    pub readout_ms: Option<f64>,
    pub readout_source: Option<String>,
    /// Exposure time of a frame (ms), where the file states it (CAMM).
    pub exposure_ms: Option<f64>,
    /// The rate the camera captured at (Hz) when it differs from playback (Android slow motion).
    pub capture_fps: Option<f64>,
}

impl CameraTags {
    /// Reads the tags from the container's metadata (format and video stream, in that order;
    /// the first value of a key wins).
    pub fn from_metadata<'a>(tags: impl IntoIterator<Item = (&'a str, &'a str)>) -> CameraTags {
        let mut out = CameraTags::default();
        for (key, value) in tags {
            let key = key.to_ascii_lowercase();
            let value = value.trim();
            if value.is_empty() {
                continue;
            }
            let text = || Some(value.to_string());
            let number = || {
                value
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v > 0.0)
            };
            match key.as_str() {
                "com.apple.quicktime.make" | "com.android.manufacturer" | "make" => {
                    out.make = out.make.take().or_else(text)
                }
                "com.apple.quicktime.model" | "com.android.model" | "model" => {
                    out.model = out.model.take().or_else(text)
                }
                "com.apple.quicktime.software" | "com.android.version" | "software" => {
                    out.software = out.software.take().or_else(text)
                }
                "com.apple.quicktime.camera.framereadouttimeinmicroseconds"
                    if out.readout_ms.is_none() =>
                {
                    if let Some(us) = number() {
                        out.readout_ms = Some(us / 1000.0);
                        out.readout_source = Some("apple".into());
                    }
                }
                "com.android.capture.fps" => out.capture_fps = out.capture_fps.or_else(number),
                _ => {}
            }
        }
        out
    }

    /// Adds what a GoPro GPMF packet says (`SROT`), unless a readout is known already.
    pub fn add_gpmf(&mut self, payload: &[u8]) {
        if self.readout_ms.is_none() {
            if let Some(ms) = gpmf_readout_ms(payload) {
                self.readout_ms = Some(ms);
                self.readout_source = Some("gpmf".into());
            }
        }
    }

    /// Adds what a CAMM packet says (type 1: exposure and rolling-shutter skew).
    pub fn add_camm(&mut self, packet: &[u8]) {
        if let Some((exposure_ns, skew_ns)) = camm_exposure(packet) {
            if self.readout_ms.is_none() && skew_ns > 0 {
                self.readout_ms = Some(skew_ns as f64 / 1e6);
                self.readout_source = Some("camm".into());
            }
            if self.exposure_ms.is_none() && exposure_ns > 0 {
                self.exposure_ms = Some(exposure_ns as f64 / 1e6);
            }
        }
    }
}

/// The `SROT` value (ms) of a GPMF payload: KLV items of a four-byte key, a type byte, a size
/// byte and a big-endian repeat count, data padded to four bytes; type 0 nests further items.
pub fn gpmf_readout_ms(payload: &[u8]) -> Option<f64> {
    let mut at = 0usize;
    while at + 8 <= payload.len() {
        let key = &payload[at..at + 4];
        let kind = payload[at + 4];
        let size = payload[at + 5] as usize;
        let repeat = u16::from_be_bytes([payload[at + 6], payload[at + 7]]) as usize;
        let len = size * repeat;
        let body = payload.get(at + 8..at + 8 + len)?;
        if kind == 0 {
            if let Some(v) = gpmf_readout_ms(body) {
                return Some(v);
            }
        } else if key == b"SROT" {
            let value = match (kind, size) {
                (b'f', 4) => f32::from_be_bytes(body.get(..4)?.try_into().ok()?) as f64,
                (b'd', 8) => f64::from_be_bytes(body.get(..8)?.try_into().ok()?),
                (b'L', 4) => u32::from_be_bytes(body.get(..4)?.try_into().ok()?) as f64,
                (b'S', 2) => u16::from_be_bytes(body.get(..2)?.try_into().ok()?) as f64,
                _ => return None,
            };
            return (value.is_finite() && value > 0.0 && value < 1000.0).then_some(value);
        }
        at += 8 + len.div_ceil(4) * 4;
    }
    None
}

/// A CAMM packet of type 1: (pixel exposure time, rolling-shutter skew), both ns.
pub fn camm_exposure(packet: &[u8]) -> Option<(i32, i32)> {
    let kind = u16::from_le_bytes(packet.get(2..4)?.try_into().ok()?);
    if kind != 1 {
        return None;
    }
    let exposure = i32::from_le_bytes(packet.get(4..8)?.try_into().ok()?);
    let skew = i32::from_le_bytes(packet.get(8..12)?.try_into().ok()?);
    Some((exposure, skew))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn klv(key: &[u8; 4], kind: u8, size: u8, data: &[u8]) -> Vec<u8> {
        let repeat = (data.len() / size.max(1) as usize) as u16;
        let mut v = key.to_vec();
        v.push(kind);
        v.push(size);
        v.extend_from_slice(&repeat.to_be_bytes());
        v.extend_from_slice(data);
        while v.len() % 4 != 0 {
            v.push(0);
        }
        v
    }

    #[test]
    fn apple_and_android_keys_are_read_and_absent_ones_stay_none() {
        let tags = CameraTags::from_metadata([
            ("com.apple.quicktime.make", "Apple"),
            ("com.apple.quicktime.model", "iPhone 13"),
            ("com.apple.quicktime.software", "17.1"),
            (
                "com.apple.quicktime.camera.framereadouttimeinmicroseconds",
                "14250",
            ),
            ("major_brand", "qt  "),
        ]);
        assert_eq!(tags.make.as_deref(), Some("Apple"));
        assert_eq!(tags.model.as_deref(), Some("iPhone 13"));
        assert_eq!(tags.software.as_deref(), Some("17.1"));
        assert_eq!(tags.readout_ms, Some(14.25));
        assert_eq!(tags.readout_source.as_deref(), Some("apple"));
        assert_eq!(tags.exposure_ms, None);
        assert_eq!(tags.capture_fps, None);
        let android = CameraTags::from_metadata([
            ("com.android.capture.fps", "240.000000"),
            ("com.android.manufacturer", "Google"),
            ("com.android.model", "Pixel 7"),
        ]);
        assert_eq!(android.capture_fps, Some(240.0));
        assert_eq!(android.make.as_deref(), Some("Google"));
        assert_eq!(android.readout_ms, None);
        assert_eq!(CameraTags::from_metadata([]), CameraTags::default());
        // Nonsense values are no values.
        let bad = CameraTags::from_metadata([
            (
                "com.apple.quicktime.camera.framereadouttimeinmicroseconds",
                "n/a",
            ),
            ("com.android.capture.fps", "-3"),
        ]);
        assert_eq!(bad, CameraTags::default());
    }

    #[test]
    fn gpmf_srot_is_found_inside_nested_streams() {
        let srot = klv(b"SROT", b'f', 4, &14.7f32.to_be_bytes());
        let name = klv(b"STNM", b'c', 1, b"Accelerometer");
        let strm = klv(b"STRM", 0, 1, &[name, srot].concat());
        let devc = klv(b"DEVC", 0, 1, &strm);
        let ms = gpmf_readout_ms(&devc).unwrap();
        assert!((ms - 14.7).abs() < 1e-5);
        let mut tags = CameraTags::default();
        tags.add_gpmf(&devc);
        assert_eq!(tags.readout_source.as_deref(), Some("gpmf"));
        // No SROT, a payload cut short, garbage: None, no panic.
        assert_eq!(
            gpmf_readout_ms(&klv(b"DEVC", 0, 1, &klv(b"STNM", b'c', 1, b"x"))),
            None
        );
        assert_eq!(gpmf_readout_ms(&devc[..devc.len() - 3]), None);
        assert_eq!(gpmf_readout_ms(&[0xFF; 37]), None);
    }

    #[test]
    fn camm_type_1_gives_exposure_and_skew() {
        let mut p = vec![0u8, 0, 1, 0];
        p.extend_from_slice(&8_000_000i32.to_le_bytes());
        p.extend_from_slice(&21_500_000i32.to_le_bytes());
        assert_eq!(camm_exposure(&p), Some((8_000_000, 21_500_000)));
        let mut tags = CameraTags::default();
        tags.add_camm(&p);
        assert_eq!(tags.readout_ms, Some(21.5));
        assert_eq!(tags.exposure_ms, Some(8.0));
        assert_eq!(tags.readout_source.as_deref(), Some("camm"));
        // Another packet type, or too short: nothing.
        assert_eq!(camm_exposure(&[0, 0, 2, 0, 1, 2, 3, 4, 5, 6, 7, 8]), None);
        assert_eq!(camm_exposure(&[0, 0, 1]), None);
    }
}
