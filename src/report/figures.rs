//! Figures in the paper's style, drawn once by backend-generic functions and written as PNG and
//! SVG: the trajectory q₂ against q₁ (Figs. 1, 15, 17) and the time histories of q̂ against q,
//! v̂ against v, α̂ and r̂ (Figs. 2, 3, 9, 12, 14, 16, 18). As in the paper, the impact times are
//! marked as ticks on the time axis and the values of α̂ and r̂ used by each jump carry a marker.

use super::{commit, temp_path};
use crate::error::{Error, Result};
use crate::observer::impact_map::wrap_half_turn;
use crate::report::tables::velocity_name;
use crate::simulate::Simulation;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// Width of a figure in pixels.
pub(crate) const WIDTH: u32 = 1150;
/// Width of the legend column at the right of each time-history panel, in pixels.
const LEGEND_WIDTH: u32 = 200;
/// Height of one panel of the time-history figure in pixels.
pub(crate) const PANEL_HEIGHT: u32 = 280;

pub(crate) type DrawResult<T> = std::result::Result<T, String>;

pub(crate) fn palette(i: usize) -> RGBColor {
    const COLORS: [RGBColor; 6] = [
        RGBColor(0, 90, 181),
        RGBColor(220, 50, 32),
        RGBColor(0, 150, 70),
        RGBColor(150, 60, 170),
        RGBColor(230, 140, 0),
        RGBColor(90, 90, 90),
    ];
    COLORS[i % COLORS.len()]
}

pub(crate) fn padded(lo: f64, hi: f64) -> Range<f64> {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let span = (hi - lo).max(1e-9);
    (lo - 0.05 * span)..(hi + 0.05 * span)
}

pub(crate) fn bounds<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

/// One line of a panel: its label, its points and whether it is the truth (dashed, thin).
pub(crate) struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub truth: bool,
}

pub(crate) struct Panel {
    pub y_desc: String,
    pub curves: Vec<Curve>,
    /// Markers (t, value) of the values used by the jumps, and what they are.
    pub markers: Vec<(f64, f64, RGBColor)>,
    pub marker_label: &'static str,
    /// Fixed y range, or None to fit the data.
    pub y_range: Option<Range<f64>>,
}

/// What the simulation's markers show.
const USED_AT_IMPACT: &str = "estimate used at an impact";

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    t_range: Range<f64>,
    impact_times: &[f64],
    caption: Option<&str>,
) -> DrawResult<()> {
    let y_range = panel.y_range.clone().unwrap_or_else(|| {
        let (lo, hi) = bounds(
            panel
                .curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| &p.1)),
        );
        padded(lo, hi)
    });
    let clamp = |y: f64| y.clamp(y_range.start, y_range.end);
    // The legend goes in its own column at the right, so that it hides no data.
    let width = area.dim_in_pixel().0;
    let (plot_area, legend_area) = area.split_horizontally(width.saturating_sub(LEGEND_WIDTH));
    let mut builder = ChartBuilder::on(&plot_area);
    builder
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70);
    if let Some(c) = caption {
        builder.caption(c, ("sans-serif", 18));
    }
    let mut chart = builder
        .build_cartesian_2d(t_range.clone(), y_range.clone())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(panel.y_desc.as_str())
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|e| e.to_string())?;
    // The impact times as ticks on the time axis, with a faint line through the panel.
    let tick = 0.06 * (y_range.end - y_range.start);
    for &t in impact_times {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(t, y_range.start), (t, y_range.end)],
                BLACK.mix(0.12),
            )))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(t, y_range.start), (t, y_range.start + tick)],
                BLACK.stroke_width(2),
            )))
            .map_err(|e| e.to_string())?;
    }
    for c in &panel.curves {
        let pts: Vec<(f64, f64)> = c.points.iter().map(|&(t, y)| (t, clamp(y))).collect();
        let color = c.color;
        // The truth thin and light, the estimate thick (plotters' dashed series leaves artefacts
        // at the velocity jumps, so the truth is told apart by weight and shade instead).
        let style = if c.truth {
            color.mix(0.55).stroke_width(1)
        } else {
            color.stroke_width(2)
        };
        // One polyline per flow interval: the jumps are discontinuities, and a thick polyline
        // folding back on itself draws miter spikes.
        for seg in split_at(&pts, impact_times) {
            chart
                .draw_series(LineSeries::new(seg, style))
                .map_err(|e| e.to_string())?;
        }
    }
    chart
        .draw_series(
            panel
                .markers
                .iter()
                .map(|&(t, y, col)| Circle::new((t, clamp(y)), 4, col.stroke_width(2))),
        )
        .map_err(|e| e.to_string())?;
    draw_legend(&legend_area, panel)
}

/// A legend drawn by hand in its own area: a line sample and the label per curve, and the marker.
fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> DrawResult<()> {
    let font = ("sans-serif", 13).into_font().color(&BLACK);
    let mut y = 16;
    for c in &panel.curves {
        let style = if c.truth {
            c.color.mix(0.55).stroke_width(1)
        } else {
            c.color.stroke_width(2)
        };
        area.draw(&PathElement::new(vec![(6, y), (30, y)], style))
            .map_err(|e| e.to_string())?;
        area.draw(&Text::new(c.label.clone(), (36, y - 7), font.clone()))
            .map_err(|e| e.to_string())?;
        y += 17;
    }
    if let Some(&(_, _, col)) = panel.markers.first() {
        area.draw(&Circle::new((18, y), 4, col.stroke_width(2)))
            .map_err(|e| e.to_string())?;
        area.draw(&Text::new(panel.marker_label, (36, y - 7), font))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Splits a time series into runs that do not straddle an impact time.
pub(crate) fn split_at(points: &[(f64, f64)], impact_times: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for (i, &p) in points.iter().enumerate() {
        if i > 0 {
            let t0 = points[i - 1].0;
            if impact_times.iter().any(|&ti| ti > t0 && ti <= p.0) {
                out.push(Vec::new());
            }
        }
        if let Some(last) = out.last_mut() {
            last.push(p);
        }
    }
    out.retain(|s| !s.is_empty());
    out
}

/// The truth (thin) and the estimate (thick) of one quantity, labelled "NAME (true)" and
/// "NAME estimate"; an empty truth is left out.
fn truth_and_estimate(
    name: &str,
    truth: Vec<(f64, f64)>,
    estimate: Vec<(f64, f64)>,
    color: RGBColor,
) -> Vec<Curve> {
    let mut out = Vec::with_capacity(2);
    if !truth.is_empty() {
        out.push(Curve {
            label: format!("{name} (true)"),
            points: truth,
            color,
            truth: true,
        });
    }
    out.push(Curve {
        label: format!("{name} estimate"),
        points: estimate,
        color,
        truth: false,
    });
    out
}

fn estimate_panels(sim: &Simulation) -> Vec<Panel> {
    let names = &sim.example.plant.coord_names;
    let rows = &sim.rows;
    let mut q = Panel {
        y_desc: "q [m]".into(),
        curves: vec![],
        markers: vec![],
        marker_label: USED_AT_IMPACT,
        y_range: None,
    };
    let mut v = Panel {
        y_desc: "v [m/s]".into(),
        curves: vec![],
        markers: vec![],
        marker_label: USED_AT_IMPACT,
        y_range: None,
    };
    for (i, name) in names.iter().enumerate() {
        let col = palette(i);
        q.curves.extend(truth_and_estimate(
            name,
            rows.iter().map(|r| (r.t_s, r.truth.q[i])).collect(),
            rows.iter().map(|r| (r.t_s, r.estimate.q_hat[i])).collect(),
            col,
        ));
        v.curves.extend(truth_and_estimate(
            &velocity_name(name),
            rows.iter().map(|r| (r.t_s, r.truth.v[i])).collect(),
            rows.iter().map(|r| (r.t_s, r.estimate.v_hat[i])).collect(),
            col,
        ));
    }
    // Fit q and v to the truth, so that an estimate's initial transient does not flatten the plot.
    for p in [&mut q, &mut v] {
        let (lo, hi) = bounds(
            p.curves
                .iter()
                .filter(|c| c.truth)
                .flat_map(|c| c.points.iter().map(|x| &x.1)),
        );
        let span = hi - lo;
        p.y_range = Some(padded(lo - 0.25 * span, hi + 0.25 * span));
    }
    let t_end = rows.last().map_or(0.0, |r| r.t_s);
    let mut panels = vec![q, v];
    let slots = &sim.slot_names;
    let constraints = &sim.example.plant.constraints;
    let mut alpha = Panel {
        y_desc: "α [rad]".into(),
        curves: vec![],
        markers: vec![],
        marker_label: USED_AT_IMPACT,
        y_range: Some(-1.7..1.7),
    };
    let mut r = Panel {
        y_desc: "r [-]".into(),
        curves: vec![],
        markers: vec![],
        marker_label: USED_AT_IMPACT,
        y_range: Some(0.0..1.5),
    };
    let estimates_alpha = rows
        .iter()
        .any(|row| row.estimate.slots.iter().any(|s| s.alpha_hat_rad.is_some()));
    for (k, name) in slots.iter().enumerate() {
        let col = palette(k);
        let series =
            |f: &dyn Fn(&crate::observer::SlotEstimate) -> Option<f64>| -> Vec<(f64, f64)> {
                rows.iter()
                    .filter_map(|row| f(&row.estimate.slots[k]).map(|y| (row.t_s, y)))
                    .collect()
            };
        let constant = |y: f64| vec![(0.0, y), (t_end, y)];
        r.curves.extend(truth_and_estimate(
            &format!("r {name}"),
            constant(constraints[k].restitution),
            series(&|s| s.r_hat),
            col,
        ));
        let alpha_true = constraints[k]
            .alpha_rad
            .map(wrap_half_turn)
            .map_or_else(Vec::new, constant);
        alpha.curves.extend(truth_and_estimate(
            &format!("α {name}"),
            alpha_true,
            series(&|s| s.alpha_hat_rad),
            col,
        ));
        for imp in sim.impacts.iter().filter(|i| i.slot == k) {
            if let Some(y) = imp.r_hat {
                r.markers.push((imp.time_s, y, col));
            }
            if let Some(y) = imp.alpha_hat_rad {
                alpha.markers.push((imp.time_s, y, col));
            }
        }
    }
    if estimates_alpha {
        panels.push(alpha);
    }
    panels.push(r);
    panels
}

/// The time-history figure: the panels one above the other on a shared time axis, the impact
/// times as ticks on each, the title over the first.
pub(crate) fn draw_estimates<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    t_range: Range<f64>,
    impact_times: &[f64],
    panels: &[Panel],
) -> DrawResult<()> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((panels.len(), 1));
    for (i, (panel, area)) in panels.iter().zip(areas.iter()).enumerate() {
        let caption = (i == 0).then_some(title);
        draw_panel(area, panel, t_range.clone(), impact_times, caption)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// The chart of a trajectory figure: q₂ against q₁ in metres, titled "TITLE — trajectory".
pub(crate) type TrajectoryChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

pub(crate) fn trajectory_axes<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    title: &str,
    xr: Range<f64>,
    yr: Range<f64>,
) -> DrawResult<TrajectoryChart<'a, DB>> {
    let mut chart = ChartBuilder::on(root)
        .caption(format!("{title} — trajectory"), ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(xr, yr)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("q₁ [m]")
        .y_desc("q₂ [m]")
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(chart)
}

/// The series' legend in a framed box at the upper right.
pub(crate) fn legend_upper_right<'a, DB: DrawingBackend + 'a>(
    chart: &mut TrajectoryChart<'a, DB>,
) -> DrawResult<()> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .draw()
        .map_err(|e| e.to_string())
}

fn draw_trajectory<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    sim: &Simulation,
) -> DrawResult<()> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let plant = &sim.example.plant;
    let n = plant.planar_masses;
    // Dense samples of the exact arc.
    let t_end = sim.arc.t_end();
    let samples = 4000;
    let pts: Vec<Vec<(f64, f64)>> = (0..n)
        .map(|j| {
            (0..=samples)
                .map(|s| {
                    let x = sim.arc.state_at(plant, t_end * s as f64 / samples as f64);
                    (x.q[2 * j], x.q[2 * j + 1])
                })
                .collect()
        })
        .collect();
    let (x_lo, x_hi) = bounds(pts.iter().flatten().map(|p| &p.0));
    let (y_lo, y_hi) = bounds(pts.iter().flatten().map(|p| &p.1));
    let xr = padded(x_lo, x_hi);
    let yr = padded(y_lo, y_hi);
    let mut chart = trajectory_axes(&root, sim.example.title, xr.clone(), yr.clone())?;
    // The boundary lines sin α q₁ − cos α q₂ + f₀ = 0 across the view.
    let mut drawn: Vec<(f64, f64)> = Vec::new();
    for c in &plant.constraints {
        let Some(alpha) = c.alpha_rad else { continue };
        // Several masses on one line (Example 3): draw the line once.
        if drawn.iter().any(|&(a, o)| a == alpha && o == c.offset) {
            continue;
        }
        drawn.push((alpha, c.offset));
        let (s, co) = alpha.sin_cos();
        let line: Vec<(f64, f64)> = if co.abs() > 1e-6 {
            (0..=100)
                .map(|i| {
                    let x = xr.start + (xr.end - xr.start) * i as f64 / 100.0;
                    (x, (s * x + c.offset) / co)
                })
                .filter(|p| p.1 >= yr.start && p.1 <= yr.end)
                .collect()
        } else {
            vec![(-c.offset / s, yr.start), (-c.offset / s, yr.end)]
        };
        chart
            .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(if plant.constraints.len() > 1 && n == 1 {
                format!("boundary {}", c.name)
            } else {
                "boundary".to_string()
            })
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    for (j, p) in pts.into_iter().enumerate() {
        let col = palette(j);
        let label = if n == 1 {
            "q(t)".to_string()
        } else {
            format!("mass {}", j + 1)
        };
        chart
            .draw_series(LineSeries::new(p, col.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
    }
    chart
        .draw_series(sim.arc.jumps().iter().filter_map(|jmp| {
            let j = plant.constraints[jmp.constraint].mass?;
            Some(Circle::new(
                (jmp.before.q[2 * j], jmp.before.q[2 * j + 1]),
                4,
                BLACK.filled(),
            ))
        }))
        .map_err(|e| e.to_string())?
        .label("impacts")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.filled()));
    legend_upper_right(&mut chart)?;
    root.present().map_err(|e| e.to_string())
}

/// Draws with `draw` into `stem.png` and `stem.svg`, each written under a temporary name first.
pub(crate) fn write_both(
    stem: &Path,
    size: (u32, u32),
    draw_png: impl FnOnce(DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult<()> + Send,
    draw_svg: impl FnOnce(DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult<()> + Send,
) -> Result<()> {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let fail = |path: &Path, message: String| Error::Figure {
        path: path.display().to_string(),
        message,
    };
    // Drawn side by side: they are independent, and the rasterised one is the slower.
    let (png_done, svg_done) = painters().join(
        || {
            let png_tmp = temp_path(&png);
            draw_png(BitMapBackend::new(&png_tmp, size).into_drawing_area())
                .map_err(|m| fail(&png, m))
                .and_then(|()| commit(&png_tmp, &png))
        },
        || {
            let svg_tmp = temp_path(&svg);
            draw_svg(SVGBackend::new(&svg_tmp, size).into_drawing_area())
                .map_err(|m| fail(&svg, m))
                .and_then(|()| commit(&svg_tmp, &svg))
        },
    );
    png_done?;
    svg_done
}

/// The two long-lived threads every figure is drawn on. plotters keeps its font per thread and
/// looks it up again through fontconfig on each new one (about 10 ms; 25 ms for a process's
/// first), so figures drawn on threads that stay keep their fonts, and two are enough to draw a
/// PNG and an SVG side by side.
pub(crate) fn painters() -> &'static rayon::ThreadPool {
    static PAINTERS: std::sync::OnceLock<rayon::ThreadPool> = std::sync::OnceLock::new();
    PAINTERS.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .thread_name(|i| format!("ricochet-figures-{i}"))
            .build()
            .expect("two threads for the figures")
    })
}

/// Loads the figures' font on both [`painters`], in the background: a run that will draw
/// starts this before it decodes, when a core is partly idle, instead of after its analysis.
pub fn warm_fonts() {
    painters().spawn_broadcast(|_| {
        let _ = FontDesc::from(("sans-serif", 13.0)).box_size("0");
    });
}

/// Writes `estimates.png|svg` and, for planar masses, `trajectory.png|svg` into `dir`.
/// Returns the paths written.
pub fn write_figures(sim: &Simulation, dir: &Path) -> Result<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();
    // The panels' series are built once and drawn twice (PNG and SVG).
    let panels = estimate_panels(sim);
    let stem = dir.join("estimates");
    let t_end = sim.rows.last().map_or(1.0, |r| r.t_s).max(1e-6);
    let impact_times: Vec<f64> = sim.impacts.iter().map(|i| i.time_s).collect();
    let title = sim.example.title;
    write_both(
        &stem,
        (WIDTH, PANEL_HEIGHT * panels.len() as u32),
        |a| draw_estimates(a, title, 0.0..t_end, &impact_times, &panels),
        |a| draw_estimates(a, title, 0.0..t_end, &impact_times, &panels),
    )?;
    written.push(stem.with_extension("png"));
    written.push(stem.with_extension("svg"));
    if sim.example.plant.planar_masses > 0 {
        let stem = dir.join("trajectory");
        write_both(
            &stem,
            (WIDTH, 700),
            |a| draw_trajectory(a, sim),
            |a| draw_trajectory(a, sim),
        )?;
        written.push(stem.with_extension("png"));
        written.push(stem.with_extension("svg"));
    }
    Ok(written)
}
