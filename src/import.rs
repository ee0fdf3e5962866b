//! Positions measured elsewhere, read as a track (pure): ricochet's own `track.csv`, and the data
//! that Tracker (Open Source Physics) exports from a point-mass track.
//!
//! Tracker's export ("File > Export > Data File") is delimited text: the track's name on the
//! first line ("mass A"), the column names on the second ("t", "x", "y", tab-separated by
//! default; comma, semicolon or space when chosen), then one row per step, blank cells where a
//! step is not marked. Several tracks in one file start with "#multi:" and a line of track
//! names; the first track's x and y are read. Positions are in the calibrated unit (metres here)
//! with y up, or in pixels (y up too) when the video was not calibrated.
//!
//! The analysis scales pixels by the ball's tracked diameter, which an export does not carry:
//! positions in metres are put on a virtual image at [`IMPORT_PX_PER_M`] (y down) with the
//! ball's true diameter, so the scale the analysis finds is that one, exactly.

use crate::error::{num, Error, Result};
use crate::track::clean::TrackRow;
use crate::track::Detection;

/// The virtual image's scale for positions given in metres (px/m).
pub const IMPORT_PX_PER_M: f64 = 1000.0;

/// The unit of a Tracker export's positions.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TrackUnits {
    /// Calibrated in metres.
    Metres,
    /// Uncalibrated pixels (y up), with the scale (px/m) the user gives.
    Pixels { px_per_m: f64 },
}

/// What a file was read as.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(rename_all = "lowercase", tag = "format")]
pub enum TrackFormat {
    /// ricochet's `track.csv`: pixels, with each detection's diameter.
    Ricochet,
    /// Tracker's data export: the track's name and the positions' unit.
    Tracker { track: String, units: TrackUnits },
}

/// An imported track, as the analysis reads a tracked video.
#[derive(Debug, Clone)]
pub struct ImportedTrack {
    pub rows: Vec<TrackRow>,
    pub format: TrackFormat,
}

fn bad(path: &str, message: impl Into<String>) -> Error {
    Error::Config {
        path: path.to_string(),
        message: message.into(),
    }
}

/// Reads `path` as ricochet's `track.csv` or a Tracker export.
pub fn read_track_file(
    path: &std::path::Path,
    ball_diameter_m: f64,
    units: TrackUnits,
) -> Result<ImportedTrack> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| bad(&name, format!("cannot read: {e}")))?;
    let text = String::from_utf8_lossy(&bytes);
    parse_track_text(&text, &name, ball_diameter_m, units)
}

/// [`read_track_file`] on the file's text (`name` for messages).
pub fn parse_track_text(
    text: &str,
    name: &str,
    ball_diameter_m: f64,
    units: TrackUnits,
) -> Result<ImportedTrack> {
    let text = text.trim_start_matches('\u{feff}');
    if text.starts_with("t_s,frame,x_px,y_px,diameter_px") {
        return parse_ricochet(text, name);
    }
    parse_tracker(text, name, ball_diameter_m, units)
}

fn parse_ricochet(text: &str, name: &str) -> Result<ImportedTrack> {
    let mut rows = Vec::new();
    // The blur streak's column, in the files that have it.
    let streak_col = text
        .lines()
        .next()
        .and_then(|h| h.split(',').position(|c| c.trim() == "streak_px"));
    for (k, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        let field = |i: usize| -> Option<f64> { cells.get(i)?.trim().parse().ok() };
        let (Some(t), Some(frame)) = (field(0), cells.get(1).and_then(|c| c.trim().parse().ok()))
        else {
            return Err(bad(name, format!("line {}: no time and frame", k + 1)));
        };
        let detection = match (field(2), field(3), field(4)) {
            (Some(x), Some(y), Some(d)) => Some(Detection {
                x_px: x,
                y_px: y,
                diameter_px: d,
                score: field(5).unwrap_or(1.0),
                streak_px: streak_col.and_then(field).unwrap_or(0.0),
                edge_cut: false,
            }),
            _ => None,
        };
        rows.push(TrackRow {
            t_s: t,
            frame,
            detection,
            duplicate: false,
            held: false,
        });
    }
    Ok(ImportedTrack {
        rows,
        format: TrackFormat::Ricochet,
    })
}

/// The delimiter of a Tracker column-name line: tab, comma, semicolon or runs of spaces.
fn split_cells(line: &str) -> Vec<String> {
    let line = line.trim_end_matches(['\r', '\n']);
    if line.contains('\t') {
        line.split('\t').map(|c| c.trim().to_string()).collect()
    } else if line.contains(';') {
        line.split(';').map(|c| c.trim().to_string()).collect()
    } else if line.contains(',') {
        line.split(',').map(|c| c.trim().to_string()).collect()
    } else {
        line.split_whitespace().map(str::to_string).collect()
    }
}

/// A cell as a number: "1.5", "1.5E-2", or with a decimal comma ("1,5") where the delimiter is
/// not a comma. None for a blank cell.
fn number(cell: &str) -> Option<f64> {
    let c = cell.trim();
    if c.is_empty() {
        return None;
    }
    c.parse().ok().or_else(|| c.replace(',', ".").parse().ok())
}

fn parse_tracker(
    text: &str,
    name: &str,
    ball_diameter_m: f64,
    units: TrackUnits,
) -> Result<ImportedTrack> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty()).peekable();
    let mut track = String::new();
    // Header lines: "#multi:", the track name(s), then the column names (the line with "t").
    let mut header: Option<Vec<String>> = None;
    for line in lines.by_ref() {
        let cells = split_cells(line);
        if cells.iter().any(|c| c == "t") {
            header = Some(cells);
            break;
        }
        if line.trim() == "#multi:" {
            continue;
        }
        if track.is_empty() {
            // A name may hold spaces ("mass A"): only tabs separate the names of several.
            track = line
                .split('\t')
                .map(str::trim)
                .find(|c| !c.is_empty())
                .unwrap_or_default()
                .to_string();
        }
    }
    let header = header.ok_or_else(|| {
        bad(
            name,
            "not ricochet's track.csv, and no Tracker column line with t, x and y: export the point-mass track's t, x and y from Tracker (File > Export > Data File)",
        )
    })?;
    let col = |n: &str| header.iter().position(|c| c == n);
    let (Some(it), Some(ix), Some(iy)) = (col("t"), col("x"), col("y")) else {
        return Err(bad(
            name,
            format!(
                "the columns are {}: t, x and y are needed",
                header.join(", ")
            ),
        ));
    };
    let px_per_m = match units {
        TrackUnits::Metres => 1.0,
        TrackUnits::Pixels { px_per_m } => {
            if !(px_per_m.is_finite() && px_per_m > 0.0) {
                return Err(Error::invalid(
                    "px-per-m",
                    num(px_per_m),
                    "the scale of the uncalibrated track in pixels per metre",
                ));
            }
            px_per_m
        }
    };
    let diameter_px = ball_diameter_m * IMPORT_PX_PER_M;
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let cells = split_cells(line);
        let at = |i: usize| cells.get(i).and_then(|c| number(c));
        let Some(t) = at(it) else {
            // Tracker leaves t blank on no row; a row without a time is not data.
            continue;
        };
        let detection = match (at(ix), at(iy)) {
            (Some(x), Some(y)) => Some(Detection {
                x_px: x / px_per_m * IMPORT_PX_PER_M,
                y_px: -y / px_per_m * IMPORT_PX_PER_M,
                diameter_px,
                score: 1.0,
                streak_px: 0.0,
                edge_cut: false,
            }),
            _ => None,
        };
        rows.push(TrackRow {
            t_s: t,
            frame: k,
            detection,
            duplicate: false,
            held: false,
        });
    }
    if rows.is_empty() {
        return Err(bad(name, "no data rows under the column names"));
    }
    rows.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok(ImportedTrack {
        rows,
        format: TrackFormat::Tracker {
            track: if track.is_empty() {
                "unnamed".into()
            } else {
                track
            },
            units,
        },
    })
}

/// The bounce times (s) of phyphox's "(In)elastic collision" experiment, from its data export
/// (the set "Energy": columns "Bounce 0 (s)" … "Bounce 5 (s)" beside the heights and energies;
/// CSV with commas, tabs or semicolons, quoted or not, decimal point or comma). Unset bounces
/// (0 or blank) are left out.
pub fn read_phyphox_bounces(path: &std::path::Path) -> Result<Vec<f64>> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| bad(&name, format!("cannot read: {e}")))?;
    parse_phyphox_bounces(&String::from_utf8_lossy(&bytes), &name)
}

/// [`read_phyphox_bounces`] on the export's text.
pub fn parse_phyphox_bounces(text: &str, name: &str) -> Result<Vec<f64>> {
    let mut lines = text
        .trim_start_matches('\u{feff}')
        .lines()
        .filter(|l| !l.trim().is_empty());
    let header = lines.next().unwrap_or_default();
    let delimiter = [',', '\t', ';']
        .into_iter()
        .max_by_key(|d| header.matches(*d).count())
        .unwrap_or(',');
    let cells = |line: &str| -> Vec<String> {
        line.split(delimiter)
            .map(|c| c.trim().trim_matches('"').to_string())
            .collect()
    };
    let names = cells(header);
    // "Bounce 3 (s)": the bounce's number and its column.
    let bounce_columns: Vec<(usize, usize)> = names
        .iter()
        .enumerate()
        .filter_map(|(i, n)| {
            let k = n.strip_prefix("Bounce ")?.strip_suffix(" (s)")?;
            Some((k.trim().parse().ok()?, i))
        })
        .collect();
    if bounce_columns.is_empty() {
        return Err(bad(
            name,
            format!(
                "no \"Bounce N (s)\" column (found: {}): export the \"Energy\" set of phyphox's (In)elastic collision experiment as CSV",
                names.join(", ")
            ),
        ));
    }
    let Some(row) = lines.next() else {
        return Err(bad(name, "the export has column names but no values"));
    };
    let values = cells(row);
    let mut times: Vec<(usize, f64)> = bounce_columns
        .iter()
        .filter_map(|&(k, i)| Some((k, number(values.get(i)?)?)))
        .filter(|(_, t)| t.is_finite() && *t > 0.0)
        .collect();
    times.sort_by_key(|(k, _)| *k);
    Ok(times.into_iter().map(|(_, t)| t).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phyphox_bounce_times_are_read_in_each_csv_flavour() {
        let comma = "\"Bounce 0 (s)\",\"Height 0 (m)\",\"Bounce 1 (s)\",\"Height 1 (m)\",\"Energy 1\",\"Bounce 2 (s)\"\n1.2E-1,0.3,3.1E-1,0.2,1,4.9E-1\n";
        assert_eq!(
            parse_phyphox_bounces(comma, "p").unwrap(),
            vec![0.12, 0.31, 0.49]
        );
        let semicolon = "Bounce 0 (s);Height 0 (m);Bounce 1 (s);Bounce 2 (s)\n0,12;0,3;0,31;0\n";
        // An unset bounce (0) is left out; decimal commas are read.
        assert_eq!(
            parse_phyphox_bounces(semicolon, "p").unwrap(),
            vec![0.12, 0.31]
        );
        let tab = "Bounce 1 (s)\tBounce 0 (s)\n0.31\t0.12\n";
        assert_eq!(parse_phyphox_bounces(tab, "p").unwrap(), vec![0.12, 0.31]);
        let e = parse_phyphox_bounces("Time (s),Amplitude\n0,1\n", "p").unwrap_err();
        assert!(e.to_string().contains("Bounce N (s)"), "{e}");
        assert!(parse_phyphox_bounces("Bounce 0 (s)\n", "p").is_err());
    }

    #[test]
    fn a_tracker_export_in_metres_is_read_onto_the_virtual_image() {
        let text = "mass A\nt\tx\ty\n0.000000000E0\t1.0E-1\t5.0E-1\n4.166666667E-3\t\t\n8.333333333E-3\t1.1E-1\t4.9E-1\n";
        let t = parse_track_text(text, "a.txt", 0.04, TrackUnits::Metres).unwrap();
        assert_eq!(
            t.format,
            TrackFormat::Tracker {
                track: "mass A".into(),
                units: TrackUnits::Metres
            }
        );
        assert_eq!(t.rows.len(), 3);
        let d = t.rows[0].detection.unwrap();
        assert!((d.x_px - 100.0).abs() < 1e-9 && (d.y_px + 500.0).abs() < 1e-9);
        assert!((d.diameter_px - 40.0).abs() < 1e-12);
        // A blank step is a gap; y up becomes the image's y down.
        assert!(t.rows[1].detection.is_none());
        assert!(t.rows[2].detection.unwrap().y_px > d.y_px);
    }

    #[test]
    fn delimiters_decimal_commas_multi_tracks_and_pixels_are_read() {
        let semicolon = "mass A\nt;x;y\n0,0;0,1;0,5\n0,01;0,2;0,4\n";
        let t = parse_track_text(semicolon, "s", 0.04, TrackUnits::Metres).unwrap();
        assert!((t.rows[1].detection.unwrap().x_px - 200.0).abs() < 1e-9);
        let comma = "mass A\nt,x,y\n0.0,0.1,0.5\n";
        assert_eq!(
            parse_track_text(comma, "c", 0.04, TrackUnits::Metres)
                .unwrap()
                .rows
                .len(),
            1
        );
        let multi = "#multi:\n\tmass A\t\tmass B\t\nt\tx\ty\tx\ty\n0\t1\t2\t3\t4\n";
        let m = parse_track_text(multi, "m", 0.04, TrackUnits::Pixels { px_per_m: 500.0 }).unwrap();
        assert!(matches!(&m.format, TrackFormat::Tracker { track, .. } if track == "mass A"));
        let d = m.rows[0].detection.unwrap();
        assert!((d.x_px - 2.0).abs() < 1e-9 && (d.y_px + 4.0).abs() < 1e-9);
    }

    #[test]
    fn ricochets_own_track_is_read_as_written() {
        let text = "t_s,frame,x_px,y_px,diameter_px,score\n0.000000,0,160.000,37.364,14.932,0.500\n0.016667,1,,,,\n";
        let t = parse_track_text(text, "track.csv", 0.04, TrackUnits::Metres).unwrap();
        assert_eq!(t.format, TrackFormat::Ricochet);
        assert_eq!(t.rows[0].detection.unwrap().diameter_px, 14.932);
        assert!(t.rows[1].detection.is_none() && t.rows[1].frame == 1);
    }

    #[test]
    fn files_that_are_neither_say_what_is_needed() {
        for text in [
            "hello\nworld\n",
            "mass A\nt\tvx\tvy\n0\t1\t2\n",
            "mass A\nt\tx\ty\n",
        ] {
            let e = parse_track_text(text, "f", 0.04, TrackUnits::Metres).unwrap_err();
            let m = e.to_string();
            assert!(
                m.contains("t, x and y") || m.contains("no data rows"),
                "{m}"
            );
        }
        let e = parse_track_text(
            "mass A\nt\tx\ty\n0\t1\t1\n",
            "f",
            0.04,
            TrackUnits::Pixels { px_per_m: 0.0 },
        );
        assert!(e.is_err());
    }
}
