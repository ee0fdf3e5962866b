//! The media layer and the commands against `ffmpeg -i CLIP -f null -` (the decoding ceiling),
//! alternated: `cargo run --release --example bench_media -- CLIP [RUNS] [WHAT…]`, default 5
//! runs, WHAT among `decode` (frames decoded, not converted), `bgr` (decoded and converted to
//! displayed BGR), `track` (`ricochet track`'s work), `analyze` (`ricochet analyze`'s work,
//! outputs to a temporary folder). Prints each one's median time and the median of its ratios
//! to the ffmpeg run beside it (the machine is shared: single runs vary by ±15 %).
//! `cli-track` and `cli-analyze` run the `ricochet` binary beside this example (build it
//! first): ffmpeg's start-up is in its time, and these count ricochet's too.
use ricochet::video::track::Silent;
use ricochet::video::Recording;
use std::path::Path;
use std::time::Instant;

fn ffmpeg_null(clip: &Path) -> f64 {
    let t = Instant::now();
    let ok = std::process::Command::new("ffmpeg")
        .args(["-v", "quiet", "-nostdin", "-i"])
        .arg(clip)
        .args(["-f", "null", "-"])
        .status()
        .expect("ffmpeg on the PATH")
        .success();
    assert!(ok, "ffmpeg failed on {}", clip.display());
    t.elapsed().as_secs_f64()
}

fn run(what: &str, clip: &Path) -> f64 {
    let t = Instant::now();
    match what {
        "decode" | "bgr" => {
            let mut r = Recording::open(clip).unwrap().frames().unwrap();
            if what == "decode" {
                while r.skip_frame().unwrap() {}
            } else {
                while r.next_frame().unwrap().is_some() {}
            }
        }
        "track" => {
            ricochet::video::track::track_video(clip, Default::default(), &mut Silent).unwrap();
        }
        "analyze" => {
            let out = std::env::temp_dir().join("ricochet-bench-analyze");
            let req = ricochet::pipeline::recording::Request {
                video: clip.to_path_buf(),
                audio: None,
                options: Default::default(),
                ball_color: None,
                out_dir: out,
            };
            let _ = ricochet::pipeline::recording::analyze_to_dir(&req, &mut Silent);
        }
        "cli-track" | "cli-analyze" => {
            let exe = std::env::current_exe().expect("this example's path");
            let ricochet = exe
                .parent()
                .and_then(|examples| examples.parent())
                .map(|release| release.join("ricochet"))
                .expect("target/release");
            let out = std::env::temp_dir().join("ricochet-bench-cli");
            let ok = std::process::Command::new(&ricochet)
                .arg(&what[4..])
                .arg(clip)
                .arg("--out")
                .arg(&out)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .status()
                .unwrap_or_else(|e| panic!("{}: {e} (cargo build --release)", ricochet.display()));
            assert!(ok.code().is_some_and(|c| c == 0 || c == 3), "{what} failed");
        }
        other => panic!("unknown: {other}"),
    }
    t.elapsed().as_secs_f64()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let mut args = std::env::args().skip(1);
    let clip = std::path::PathBuf::from(args.next().expect("a clip"));
    let runs: usize = args
        .next()
        .map_or(5, |r| r.parse().expect("RUNS: a number"));
    let mut whats: Vec<String> = args.collect();
    if whats.is_empty() {
        whats = ["decode", "bgr", "track", "analyze"]
            .map(String::from)
            .to_vec();
    }
    println!("{}: {runs} alternated pairs each", clip.display());
    for what in &whats {
        let (mut ours, mut theirs, mut ratios) = (vec![], vec![], vec![]);
        for _ in 0..runs.max(1) {
            let f = ffmpeg_null(&clip);
            let o = run(what, &clip);
            ours.push(o);
            theirs.push(f);
            ratios.push(o / f);
        }
        println!(
            "  {what:8} {:.3} s, ffmpeg -f null {:.3} s: ratio median {:.2} (min {:.2}, max {:.2})",
            median(&mut ours),
            median(&mut theirs),
            median(&mut ratios.clone()),
            ratios.iter().copied().fold(f64::MAX, f64::min),
            ratios.iter().copied().fold(0.0, f64::max),
        );
    }
}
