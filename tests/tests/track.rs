//! Ball tracking on frames drawn in memory with exact truth (no video codec involved).

use ricochet::track::background::Background;
use ricochet::track::blobs::{coverage, moments, Rect};
use ricochet::track::synth::{add_noise, draw_ball, fill_rect, wall};
use ricochet::track::tracker::{Tracker, TrackerConfig};
use ricochet::track::{parse_ball_color, Image};

const W: usize = 320;
const H: usize = 240;
const ORANGE: [u8; 3] = [20, 120, 245];
const WHITE: [u8; 3] = [245, 245, 245];
const YELLOW_GREEN: [u8; 3] = [40, 230, 200];

fn background(scene: &[u8]) -> Background {
    Background::median(&[scene], W, H).unwrap()
}

#[test]
fn coverage_moments_give_the_centre_and_diameter_to_a_fraction_of_a_pixel() {
    let scene = wall(W, H);
    let bg = background(&scene);
    for &(cx, cy, d) in &[
        (100.3, 80.7, 12.0),
        (200.55, 150.25, 20.0),
        (50.9, 60.1, 8.0),
    ] {
        let mut f = scene.clone();
        draw_ball(&mut f, W, (cx, cy), (cx, cy), d, ORANGE);
        let img = Image::new(&f, W, H).unwrap();
        let c = [ORANGE[0] as f64, ORANGE[1] as f64, ORANGE[2] as f64];
        let rect = Rect::around(cx, cy, d, W, H).unwrap();
        let m = moments(rect, |x, y| {
            coverage(&img, &bg, c, x, y, 30.0)
                .filter(|a| *a > 0.0)
                .unwrap_or(0.0)
        })
        .unwrap();
        assert!(
            (m.cx - cx).abs() < 0.05 && (m.cy - cy).abs() < 0.05,
            "centre {:.3},{:.3} vs {cx},{cy}",
            m.cx,
            m.cy
        );
        assert!(
            (m.diameter / d - 1.0).abs() < 0.02,
            "diameter {} vs {d}",
            m.diameter
        );
        assert!((m.coverage_likeness() - 1.0).abs() < 0.05);
    }
}

#[test]
fn a_blur_streak_gives_its_centre_and_the_ball_diameter_from_its_short_axis() {
    let scene = wall(W, H);
    let bg = background(&scene);
    let mut f = scene.clone();
    let (tx, ty) = draw_ball(&mut f, W, (100.0, 100.0), (140.0, 121.0), 14.0, ORANGE);
    let img = Image::new(&f, W, H).unwrap();
    let c = [ORANGE[0] as f64, ORANGE[1] as f64, ORANGE[2] as f64];
    let rect = Rect::around(tx, ty, 40.0, W, H).unwrap();
    let m = moments(rect, |x, y| {
        coverage(&img, &bg, c, x, y, 30.0).unwrap_or(0.0)
    })
    .unwrap();
    assert!(
        (m.cx - tx).abs() < 0.1 && (m.cy - ty).abs() < 0.1,
        "centre {},{} vs {tx},{ty}",
        m.cx,
        m.cy
    );
    assert!(
        (m.diameter / 14.0 - 1.0).abs() < 0.03,
        "diameter {}",
        m.diameter
    );
    let len = 40f64.hypot(21.0);
    assert!(
        (m.streak / len - 1.0).abs() < 0.1,
        "streak {} vs {len}",
        m.streak
    );
    assert!((m.coverage_likeness() - 1.0).abs() < 0.06);
}

/// A detection: centre x, y and diameter (px).
type Found = (f64, f64, f64);

/// A ball thrown through a scene with an orange box; returns (truth, detections) per frame.
fn throw(
    color: [u8; 3],
    noise: f64,
    with_box: bool,
    frames: usize,
) -> (Vec<(f64, f64)>, Vec<Option<Found>>) {
    let mut scene = wall(W, H);
    if with_box {
        fill_rect(&mut scene, W, 220, 150, 260, 190, ORANGE);
    }
    // The background is the median of frames in which the ball moves: build it like the video
    // edge does, from the frames themselves.
    let pos = |k: usize| {
        let t = k as f64 / 60.0;
        (30.0 + 250.0 * t, 200.0 - 300.0 * t + 250.0 * t * t)
    };
    let render = |k: usize| {
        let mut f = scene.clone();
        let p = pos(k);
        draw_ball(&mut f, W, p, p, 10.0, color);
        add_noise(&mut f, noise, k as u64);
        f
    };
    let sample: Vec<Vec<u8>> = (0..frames).step_by(2).map(render).collect();
    let refs: Vec<&[u8]> = sample.iter().map(|f| f.as_slice()).collect();
    let bg = Background::median(&refs, W, H).unwrap();
    let mut tracker = Tracker::new(bg, TrackerConfig::default());
    let mut dets: Vec<Option<Found>> = vec![None; frames];
    for k in 0..frames {
        let f = render(k);
        let mut img = Image::new(&f, W, H).unwrap();
        for (idx, d) in tracker.process(k, k as f64 / 60.0, &mut img) {
            dets[idx] = Some((d.x_px, d.y_px, d.diameter_px));
        }
    }
    ((0..frames).map(pos).collect(), dets)
}

#[test]
fn a_thrown_ball_is_tracked_and_a_static_look_alike_never_is() {
    let (truth, dets) = throw(ORANGE, 2.0, true, 60);
    let found: Vec<usize> = (0..truth.len()).filter(|&k| dets[k].is_some()).collect();
    assert!(
        found.len() as f64 >= 0.9 * truth.len() as f64,
        "{} of {} frames",
        found.len(),
        truth.len()
    );
    let mut ss = 0.0;
    for &k in &found {
        let (x, y, d) = dets[k].unwrap();
        ss += (x - truth[k].0).powi(2) + (y - truth[k].1).powi(2);
        assert!((d / 10.0 - 1.0).abs() < 0.1, "frame {k}: diameter {d}");
        // Never on the box (220–260 × 150–190; the ball's path passes above it).
        assert!(
            !((215.0..265.0).contains(&x) && (145.0..195.0).contains(&y)),
            "frame {k}: a detection on the box"
        );
    }
    let rms = (ss / found.len() as f64).sqrt();
    assert!(rms < 0.5, "centre RMS {rms} px");
}

#[test]
fn white_and_yellow_green_balls_are_tracked_without_flags() {
    for color in [WHITE, YELLOW_GREEN] {
        let (truth, dets) = throw(color, 1.0, false, 50);
        let found = dets.iter().filter(|d| d.is_some()).count();
        assert!(
            found as f64 >= 0.9 * truth.len() as f64,
            "{color:?}: {found} of {}",
            truth.len()
        );
    }
}

#[test]
fn nothing_moving_means_no_detection() {
    let mut scene = wall(W, H);
    fill_rect(&mut scene, W, 100, 100, 112, 112, ORANGE);
    draw_ball(&mut scene, W, (200.0, 60.0), (200.0, 60.0), 10.0, ORANGE);
    let bg = Background::median(&[scene.as_slice()], W, H).unwrap();
    let mut tracker = Tracker::new(bg, TrackerConfig::default());
    for k in 0..30 {
        let mut f = scene.clone();
        add_noise(&mut f, 2.0, k);
        let mut img = Image::new(&f, W, H).unwrap();
        assert!(
            tracker
                .process(k as usize, k as f64 / 30.0, &mut img)
                .is_empty(),
            "frame {k}"
        );
    }
}

#[test]
fn ball_colour_presets_and_ranges() {
    assert!(parse_ball_color("orange").is_ok());
    assert!(parse_ball_color("Yellow-Green").is_ok());
    let (lo, hi) = parse_ball_color("5,100,100:25,255,255").unwrap();
    assert_eq!((lo, hi), ([5.0, 100.0, 100.0], [25.0, 255.0, 255.0]));
    for bad in [
        "purple",
        "5,100:25,255,255",
        "200,0,0:10,10,10",
        "a,b,c:d,e,f",
    ] {
        let e = parse_ball_color(bad).unwrap_err().to_string();
        assert!(e.contains("ball-color") && e.contains("orange"), "{e}");
    }
}

#[test]
fn the_background_follows_a_slow_change_of_light() {
    // 8 s at 30 fps: the light warms (a camera's auto white balance: red +40, blue −40 grey
    // levels) while the ball bounces across the wall. A background frozen at the start sees the
    // whole wall as foreground after a few seconds; the refreshed one keeps the ball found.
    let scene = wall(W, H);
    let fps = 30.0;
    let frames = 240;
    let pos = |k: usize| {
        let t = k as f64 / fps;
        let phase = (t * 1.2).rem_euclid(1.0);
        (30.0 + 32.0 * t, 200.0 - 160.0 * 4.0 * phase * (1.0 - phase))
    };
    let render = |k: usize| {
        let shift = (40.0 * k as f64 / frames as f64) as u8;
        let mut f: Vec<u8> = scene
            .chunks(3)
            .flat_map(|p| [p[0].saturating_sub(shift), p[1], p[2].saturating_add(shift)])
            .collect();
        let p = pos(k);
        draw_ball(&mut f, W, p, p, 12.0, ORANGE);
        add_noise(&mut f, 2.0, k as u64);
        f
    };
    let sample: Vec<Vec<u8>> = (0..15).map(|k| render(2 * k)).collect();
    let refs: Vec<&[u8]> = sample.iter().map(|f| f.as_slice()).collect();
    let mut tracker = Tracker::new(
        Background::median(&refs, W, H).unwrap(),
        TrackerConfig::default(),
    );
    let mut found = vec![None; frames];
    for k in 0..frames {
        let f = render(k);
        let mut img = Image::new(&f, W, H).unwrap();
        for (idx, d) in tracker.process(k, k as f64 / fps, &mut img) {
            found[idx] = Some((d.x_px, d.y_px));
        }
    }
    // The last 4 s (shifted by 20 to 40 levels, past the foreground threshold).
    let late: Vec<usize> = (frames / 2..frames).collect();
    let hits: Vec<usize> = late
        .iter()
        .copied()
        .filter(|&k| found[k].is_some())
        .collect();
    assert!(
        hits.len() as f64 >= 0.9 * late.len() as f64,
        "{} of {} late frames",
        hits.len(),
        late.len()
    );
    for &k in &hits {
        let (x, y) = found[k].unwrap();
        let (tx, ty) = pos(k);
        assert!(
            (x - tx).hypot(y - ty) < 1.0,
            "frame {k}: ({x:.2}, {y:.2}) vs ({tx:.2}, {ty:.2})"
        );
    }
}

/// A frame the reader says nothing moved in, counting the rows it is asked to make.
struct StillFrame<'a> {
    image: Image<'a>,
    still: bool,
    rows_made: &'a std::cell::Cell<usize>,
}

impl ricochet::track::FrameRows for StillFrame<'_> {
    fn size(&self) -> (usize, usize) {
        (self.image.width, self.image.height)
    }
    fn rows(&mut self, y0: usize, y1: usize) -> Image<'_> {
        self.rows_made.set(self.rows_made.get() + (y1 - y0));
        self.image
    }
    fn still(&self) -> bool {
        self.still
    }
}

#[test]
fn frames_in_which_nothing_moves_are_not_searched_and_the_throw_after_them_is_found() {
    // A ball at rest for 40 frames (still, as the reader measures it), then thrown: the still
    // frames after the first are not searched (no row made), and the throw is found at the same
    // frames and places as when every frame is searched.
    let scene = wall(W, H);
    let rest = (60.0, 180.0);
    let pos = |k: usize| {
        if k < 40 {
            return rest;
        }
        let t = (k - 40) as f64 / 60.0;
        (rest.0 + 250.0 * t, rest.1 - 300.0 * t + 250.0 * t * t)
    };
    let render = |k: usize| {
        let mut f = scene.clone();
        let p = pos(k);
        draw_ball(&mut f, W, p, p, 10.0, ORANGE);
        f
    };
    let bg = Background::median(&[scene.as_slice()], W, H).unwrap();
    let run = |say_still: bool| {
        let mut tracker = Tracker::new(bg.clone(), TrackerConfig::default());
        let rows_made = std::cell::Cell::new(0);
        let mut found = Vec::new();
        let mut rows_in_rest = 0;
        for k in 0..70 {
            let f = render(k);
            let mut frame = StillFrame {
                image: Image::new(&f, W, H).unwrap(),
                still: say_still && (1..40).contains(&k),
                rows_made: &rows_made,
            };
            found.extend(tracker.process(k, k as f64 / 60.0, &mut frame));
            if k == 39 {
                rows_in_rest = rows_made.get();
            }
        }
        (found, rows_in_rest)
    };
    let (searched, rows_searched) = run(false);
    let (skipped, rows_skipped) = run(true);
    assert!(rows_searched >= 40 * H, "{rows_searched}");
    // The first frame is searched, and the background refreshed every half-second (twice).
    assert!(
        rows_skipped <= 3 * H,
        "{rows_skipped} rows made in the rest"
    );
    assert!(searched.iter().any(|(k, _)| *k >= 40), "the throw is found");
    assert_eq!(skipped, searched);
}
