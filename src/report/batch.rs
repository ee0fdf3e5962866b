//! The report across a batch, rebuilt from the saved `record.json` files alone (no video is
//! decoded): `results.csv`, `report.md`, a self-contained `report.html` (the figure inlined as
//! SVG) and `restitution.png|svg` (r̂ per recording with its spread over impacts, grouped by tag).

use super::figures::{palette, DrawResult};
use super::write_atomic;
use crate::batch::{MANIFEST_FILE, RECORD_FILE};
use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Which figure formats to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Png,
    Svg,
    Both,
}

impl std::str::FromStr for Format {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "png" => Ok(Format::Png),
            "svg" => Ok(Format::Svg),
            "both" => Ok(Format::Both),
            other => Err(Error::invalid("format", other, "png, svg or both")),
        }
    }
}

/// The figure's size and type, for a paper's column.
#[derive(Debug, Clone, Copy)]
pub struct Style {
    pub format: Format,
    pub width: u32,
    pub height: u32,
    pub font_size: u32,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            format: Format::Both,
            width: 1100,
            height: 600,
            font_size: 16,
        }
    }
}

/// One recording's record, as the report reads it.
#[derive(Debug, Clone)]
pub struct Row {
    pub path: String,
    pub label: String,
    pub tags: BTreeMap<String, String>,
    pub status: String,
    pub stage: String,
    pub message: String,
    /// ok, doubtful or failed (the analysis's verdict; empty when it did not run).
    pub verdict: String,
    pub r_hat: Option<f64>,
    pub r_sd: Option<f64>,
    pub r_ci95: Option<[f64; 2]>,
    pub per_impact: Vec<f64>,
    pub alpha_deg: Option<f64>,
    pub acoustic_r: Option<f64>,
    /// The air drag the analysis used (m/s; None for none), where it came from, and the r̂ of
    /// the drag-free model.
    pub terminal_speed_mps: Option<f64>,
    pub drag_source: String,
    pub r_hat_without_drag: Option<f64>,
    pub impacts: usize,
}

impl Row {
    /// The tags as `key=value` joined by `sep`.
    pub fn tags_text(&self, sep: &str) -> String {
        self.tags
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(sep)
    }
}

fn tag_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn row_of(v: &Value) -> Row {
    let res = &v["result"];
    Row {
        path: v["path"].as_str().unwrap_or("").to_string(),
        label: v["label"].as_str().unwrap_or("").to_string(),
        tags: v["tags"]
            .as_object()
            .map(|m| m.iter().map(|(k, v)| (k.clone(), tag_text(v))).collect())
            .unwrap_or_default(),
        status: v["status"].as_str().unwrap_or("unknown").to_string(),
        stage: v["stage"].as_str().unwrap_or("").to_string(),
        message: v["message"].as_str().unwrap_or("").to_string(),
        verdict: res["verdict"].as_str().unwrap_or("").to_string(),
        r_hat: res["restitution"].as_f64(),
        r_sd: res["restitution_sd"].as_f64(),
        r_ci95: res["restitution_ci95"]
            .as_array()
            .and_then(|a| Some([a.first()?.as_f64()?, a.get(1)?.as_f64()?])),
        per_impact: res["restitution_per_impact"]
            .as_array()
            .map(|a| a.iter().filter_map(Value::as_f64).collect())
            .unwrap_or_default(),
        alpha_deg: res["alpha_deg"].as_f64(),
        acoustic_r: res["acoustic_restitution"].as_f64(),
        terminal_speed_mps: res["terminal_speed_mps"].as_f64(),
        drag_source: res["drag_source"].as_str().unwrap_or("").to_string(),
        r_hat_without_drag: res["restitution_without_drag"].as_f64(),
        impacts: res["impacts"].as_u64().unwrap_or(0) as usize,
    }
}

/// The row of a recording a batch lists ([`MANIFEST_FILE`]) but that has no record.
fn unfinished(path: &str) -> Row {
    Row {
        path: path.to_string(),
        label: path.to_string(),
        tags: BTreeMap::new(),
        status: "unfinished".into(),
        stage: String::new(),
        message: "no record: its analysis did not finish (a cancelled task or a stopped run); \
                  run the batch again to finish it"
            .into(),
        verdict: String::new(),
        r_hat: None,
        r_sd: None,
        r_ci95: None,
        per_impact: Vec::new(),
        alpha_deg: None,
        acoustic_r: None,
        terminal_speed_mps: None,
        drag_source: String::new(),
        r_hat_without_drag: None,
        impacts: 0,
    }
}

/// The recordings the batches in `dirs` list.
fn listed(dirs: &[PathBuf]) -> Result<Vec<String>> {
    let mut paths = Vec::new();
    for d in dirs {
        let p = d.join(MANIFEST_FILE);
        let Ok(text) = std::fs::read_to_string(&p) else {
            continue;
        };
        let v: Value = serde_json::from_str(&text).map_err(|e| Error::Config {
            path: p.display().to_string(),
            message: format!("not a ricochet batch list: {e}"),
        })?;
        paths.extend(
            v["recordings"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|r| r["path"].as_str().map(String::from)),
        );
    }
    Ok(paths)
}

/// Every `record.json` under the directories (several shards' outputs merge), sorted by path;
/// a recording found twice keeps its newest record. A recording a batch lists without a record
/// is an `unfinished` row.
pub fn collect(dirs: &[PathBuf]) -> Result<Vec<Row>> {
    let mut found: BTreeMap<String, (std::time::SystemTime, Row)> = BTreeMap::new();
    for d in dirs {
        if !d.is_dir() {
            return Err(Error::Config {
                path: d.display().to_string(),
                message: "not a folder of batch outputs".into(),
            });
        }
        let mut stack = vec![d.clone()];
        while let Some(dir) = stack.pop() {
            let Ok(rd) = std::fs::read_dir(&dir) else {
                continue;
            };
            for e in rd.flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.file_name().is_some_and(|n| n == RECORD_FILE) {
                    let text = std::fs::read_to_string(&p).map_err(|e| Error::Config {
                        path: p.display().to_string(),
                        message: format!("cannot read: {e}"),
                    })?;
                    let v: Value = serde_json::from_str(&text).map_err(|e| Error::Config {
                        path: p.display().to_string(),
                        message: format!("not a ricochet record: {e}"),
                    })?;
                    let row = row_of(&v);
                    let t = e
                        .metadata()
                        .and_then(|m| m.modified())
                        .unwrap_or(std::time::UNIX_EPOCH);
                    match found.get(&row.path) {
                        Some((t0, _)) if *t0 >= t => {}
                        _ => {
                            found.insert(row.path.clone(), (t, row));
                        }
                    }
                }
            }
        }
    }
    let mut rows: BTreeMap<String, Row> = found.into_iter().map(|(k, (_, row))| (k, row)).collect();
    for path in listed(dirs)? {
        rows.entry(path.clone())
            .or_insert_with(|| unfinished(&path));
    }
    Ok(rows.into_values().collect())
}

fn f(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(String::new, |v| format!("{v:.digits$}"))
}

fn tag_keys(rows: &[Row]) -> Vec<String> {
    let mut keys: Vec<String> = rows.iter().flat_map(|r| r.tags.keys().cloned()).collect();
    keys.sort();
    keys.dedup();
    keys
}

/// `results.csv`: one row per recording; the tags both as one `k=v; …` column and one column each.
pub fn write_results_csv(rows: &[Row], path: &Path) -> Result<()> {
    let keys = tag_keys(rows);
    write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        let mut header: Vec<String> = [
            "path",
            "label",
            "tags",
            "verdict",
            "r_hat",
            "r_hat_sd",
            "r_hat_ci95_lo",
            "r_hat_ci95_hi",
            "alpha_hat_deg",
            "acoustic_r",
            "terminal_speed_mps",
            "drag_source",
            "r_hat_without_drag",
            "impacts",
            "status",
            "stage",
            "message",
        ]
        .map(String::from)
        .to_vec();
        header.extend(keys.iter().map(|k| format!("tag_{k}")));
        out.write_record(&header)?;
        for r in rows {
            let mut rec = vec![
                r.path.clone(),
                r.label.clone(),
                r.tags_text("; "),
                r.verdict.clone(),
                f(r.r_hat, 5),
                f(r.r_sd, 5),
                f(r.r_ci95.map(|c| c[0]), 5),
                f(r.r_ci95.map(|c| c[1]), 5),
                f(r.alpha_deg, 3),
                f(r.acoustic_r, 5),
                f(r.terminal_speed_mps, 3),
                r.drag_source.clone(),
                f(r.r_hat_without_drag, 5),
                r.impacts.to_string(),
                r.status.clone(),
                r.stage.clone(),
                r.message.clone(),
            ];
            rec.extend(
                keys.iter()
                    .map(|k| r.tags.get(k).cloned().unwrap_or_default()),
            );
            out.write_record(&rec)?;
        }
        out.flush()
    })
}

/// The successful recordings that share one value of a tag.
struct TagGroup {
    value: String,
    recordings: usize,
    r_mean: f64,
    /// None for a single recording.
    r_sd: Option<f64>,
    alpha_mean_deg: Option<f64>,
}

/// Per tag key, its values' groups.
fn groups(rows: &[Row]) -> Vec<(String, Vec<TagGroup>)> {
    let ok: Vec<&Row> = rows.iter().filter(|r| r.r_hat.is_some()).collect();
    tag_keys(rows)
        .into_iter()
        .map(|key| {
            let mut by: BTreeMap<String, Vec<&Row>> = BTreeMap::new();
            for r in &ok {
                by.entry(r.tags.get(&key).cloned().unwrap_or_else(|| "(none)".into()))
                    .or_default()
                    .push(r);
            }
            let stats = by
                .into_iter()
                .map(|(value, rs)| {
                    let v: Vec<f64> = rs.iter().filter_map(|r| r.r_hat).collect();
                    let n = v.len();
                    let mean = v.iter().sum::<f64>() / n as f64;
                    let sd = (n > 1).then(|| {
                        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
                    });
                    let a: Vec<f64> = rs.iter().filter_map(|r| r.alpha_deg).collect();
                    let alpha = (!a.is_empty()).then(|| a.iter().sum::<f64>() / a.len() as f64);
                    TagGroup {
                        value,
                        recordings: n,
                        r_mean: mean,
                        r_sd: sd,
                        alpha_mean_deg: alpha,
                    }
                })
                .collect();
            (key, stats)
        })
        .collect()
}

/// One table of the report, as plain text cells (each format escapes them its own way).
struct Table {
    title: String,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

/// What the report says before its tables.
fn intro(rows: &[Row]) -> String {
    let count = |status: &str| rows.iter().filter(|r| r.status == status).count();
    let unfinished = match count("unfinished") {
        0 => String::new(),
        n => format!(", {n} unfinished"),
    };
    format!(
        "{} recordings: {} analysed, {} failed{unfinished}. r̂ is the restitution coefficient (median over a recording's converged impacts, ± the sd over them), α̂ the surface angle.",
        rows.len(),
        count("ok"),
        rows.len() - count("ok") - count("unfinished"),
    )
}

/// The table of recordings, then one per tag key (its values, with the mean and sd of r̂).
fn tables(rows: &[Row]) -> Vec<Table> {
    let strings = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let mut out = vec![Table {
        title: "Recordings".into(),
        header: strings(&[
            "#",
            "recording",
            "label",
            "tags",
            "r̂",
            "sd",
            "α̂ [deg]",
            "acoustic r",
            "impacts",
            "status",
        ]),
        rows: rows
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let status = if r.status == "ok" {
                    // The analysis ran: its verdict (doubtful ones are flagged, not hidden).
                    if r.verdict.is_empty() {
                        "ok".to_string()
                    } else {
                        r.verdict.clone()
                    }
                } else if r.stage.is_empty() {
                    format!("{}: {}", r.status, r.message)
                } else {
                    format!("{} ({}): {}", r.status, r.stage, r.message)
                };
                vec![
                    (k + 1).to_string(),
                    r.path.clone(),
                    r.label.clone(),
                    r.tags_text(", "),
                    f(r.r_hat, 4),
                    f(r.r_sd, 4),
                    f(r.alpha_deg, 2),
                    f(r.acoustic_r, 4),
                    r.impacts.to_string(),
                    status,
                ]
            })
            .collect(),
    }];
    for (key, stats) in groups(rows) {
        out.push(Table {
            title: format!("By {key}"),
            header: vec![
                key.clone(),
                "recordings".into(),
                "r̂ mean".into(),
                "r̂ sd".into(),
                "α̂ mean [deg]".into(),
            ],
            rows: stats
                .into_iter()
                .map(|g| {
                    vec![
                        g.value,
                        g.recordings.to_string(),
                        format!("{:.4}", g.r_mean),
                        f(g.r_sd, 4),
                        f(g.alpha_mean_deg, 2),
                    ]
                })
                .collect(),
        });
    }
    out
}

fn markdown(rows: &[Row], figure: &str) -> String {
    let cell = |c: &str| c.replace('|', "\\|");
    let line = |cells: &[String]| {
        format!(
            "| {} |\n",
            cells
                .iter()
                .map(|c| cell(c))
                .collect::<Vec<_>>()
                .join(" | ")
        )
    };
    let mut s = format!(
        "# ricochet batch report\n\n{}\n\n![r̂ per recording]({figure})\n",
        intro(rows)
    );
    for t in tables(rows) {
        s.push_str(&format!("\n## {}\n\n", t.title));
        s.push_str(&line(&t.header));
        s.push_str(&line(&vec!["---".to_string(); t.header.len()]));
        for r in &t.rows {
            s.push_str(&line(r));
        }
    }
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn html(rows: &[Row], svg: &str) -> String {
    let mut s = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>ricochet batch report</title>\n<style>body{font-family:sans-serif;margin:2em;max-width:1200px}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:left}th{background:#eee}.failed{color:#b00}</style></head><body>\n<h1>ricochet batch report</h1>\n",
    );
    s.push_str(&format!(
        "<p>{}</p>\n<figure>{svg}</figure>\n",
        esc(&intro(rows))
    ));
    for t in tables(rows) {
        s.push_str(&format!("<h2>{}</h2>\n<table><tr>", esc(&t.title)));
        for h in &t.header {
            s.push_str(&format!("<th>{}</th>", esc(h)));
        }
        s.push_str("</tr>\n");
        for r in &t.rows {
            s.push_str("<tr>");
            for c in r {
                let class = if c.starts_with("failed (") || c.starts_with("unfinished: ") {
                    " class=\"failed\""
                } else {
                    ""
                };
                s.push_str(&format!("<td{class}>{}</td>", esc(c)));
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</table>\n");
    }
    s.push_str("</body></html>\n");
    s
}

/// The grouping of the figure: the first tag key's values, or one group.
fn figure_groups(rows: &[Row]) -> (String, Vec<String>) {
    match tag_keys(rows).into_iter().next() {
        Some(key) => {
            // Only groups with an estimate to draw.
            let mut values: Vec<String> = rows
                .iter()
                .filter(|r| r.r_hat.is_some())
                .map(|r| r.tags.get(&key).cloned().unwrap_or_else(|| "(none)".into()))
                .collect();
            values.sort();
            values.dedup();
            (key, values)
        }
        None => (String::new(), vec![String::new()]),
    }
}

fn draw_restitution<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    rows: &[Row],
    style: &Style,
) -> DrawResult<()> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let ok: Vec<(usize, &Row)> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r.r_hat.is_some())
        .collect();
    let (key, values) = figure_groups(rows);
    let (lo, hi) = ok
        .iter()
        .flat_map(|(_, r)| {
            let sd = r.r_sd.unwrap_or(0.0);
            let mut v = vec![r.r_hat.unwrap_or(0.0) - sd, r.r_hat.unwrap_or(0.0) + sd];
            v.extend(r.per_impact.iter().copied());
            v
        })
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    let pad = ((hi - lo) * 0.15).max(0.01);
    let fs = style.font_size;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "restitution coefficient per recording",
            ("sans-serif", fs + 4),
        )
        .margin(12)
        .x_label_area_size(fs * 3)
        .y_label_area_size(fs * 4)
        .build_cartesian_2d(0.5f64..(rows.len() as f64 + 0.5), (lo - pad)..(hi + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("recording (# in results.csv and the report's table)")
        .y_desc("r̂ [-]")
        .x_labels(rows.len().clamp(1, 30))
        .x_label_formatter(&|x| format!("{}", x.round() as i64))
        .label_style(("sans-serif", fs))
        .axis_desc_style(("sans-serif", fs))
        .draw()
        .map_err(|e| e.to_string())?;
    for (g, value) in values.iter().enumerate() {
        let col = palette(g);
        let members: Vec<&(usize, &Row)> = ok
            .iter()
            .filter(|(_, r)| {
                key.is_empty() || r.tags.get(&key).map_or("(none)", |v| v.as_str()) == value
            })
            .collect();
        let label = if key.is_empty() {
            "r̂ ± sd over impacts".to_string()
        } else {
            format!("{key} = {value}")
        };
        chart
            .draw_series(members.iter().map(|(k, r)| {
                let x = *k as f64 + 1.0;
                let y = r.r_hat.unwrap_or(0.0);
                let sd = r.r_sd.unwrap_or(0.0);
                ErrorBar::new_vertical(x, y - sd, y, y + sd, col.filled(), 10)
            }))
            .map_err(|e| e.to_string())?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, col.filled()));
        chart
            .draw_series(members.iter().flat_map(|(k, r)| {
                r.per_impact
                    .iter()
                    .map(move |&v| Circle::new((*k as f64 + 1.0, v), 2, col.mix(0.4).filled()))
            }))
            .map_err(|e| e.to_string())?;
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", fs))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// Writes the tables and figures of `rows` into `out`; returns the paths written.
pub fn write_report(rows: &[Row], out: &Path, style: &Style) -> Result<Vec<PathBuf>> {
    crate::report::ensure_dir(out)?;
    let mut written = Vec::new();
    let csv = out.join("results.csv");
    write_results_csv(rows, &csv)?;
    written.push(csv);
    let fig_err = |path: &Path, message: String| Error::Figure {
        path: path.display().to_string(),
        message,
    };
    let size = (style.width.max(200), style.height.max(150));
    // The SVG text, for the HTML (inlined) and for restitution.svg.
    let mut svg = String::new();
    draw_restitution(
        SVGBackend::with_string(&mut svg, size).into_drawing_area(),
        rows,
        style,
    )
    .map_err(|m| fig_err(&out.join("restitution.svg"), m))?;
    let stem = out.join("restitution");
    if style.format != Format::Png {
        let p = stem.with_extension("svg");
        write_atomic(&p, |w| w.write_all(svg.as_bytes()))?;
        written.push(p);
    }
    if style.format != Format::Svg {
        let p = stem.with_extension("png");
        let tmp = super::temp_path(&p);
        draw_restitution(
            BitMapBackend::new(&tmp, size).into_drawing_area(),
            rows,
            style,
        )
        .map_err(|m| fig_err(&p, m))?;
        super::commit(&tmp, &p)?;
        written.push(p);
    }
    let figure = if style.format == Format::Png {
        "restitution.png"
    } else {
        "restitution.svg"
    };
    let md = out.join("report.md");
    write_atomic(&md, |w| w.write_all(markdown(rows, figure).as_bytes()))?;
    written.push(md);
    let page = out.join("report.html");
    // The XML declaration of the SVG is not allowed inside HTML.
    let inline = svg.trim_start_matches(|c| c != '<').to_string();
    let inline = if inline.starts_with("<?xml") {
        inline
            .split_once("?>")
            .map_or(inline.clone(), |(_, rest)| rest.trim_start().to_string())
    } else {
        inline
    };
    write_atomic(&page, |w| w.write_all(html(rows, &inline).as_bytes()))?;
    written.push(page);
    Ok(written)
}
