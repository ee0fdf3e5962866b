//! Encoding a rendered scene ([`crate::render::Scene`]) to H.264 with its truth files.

use super::track::Progress;
use super::VideoWriter;
use crate::error::Result;
use crate::render::Scene;
use crate::report::{commit, write_atomic};
use std::path::{Path, PathBuf};

/// Writes the video and `<stem>.truth.csv`, `<stem>.impacts.csv`, `<stem>.camera.json` beside
/// it; the video is written under a temporary name first.
pub fn write_recording(
    scene: &Scene,
    out: &Path,
    progress: &mut dyn Progress,
) -> Result<Vec<PathBuf>> {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "render".into());
    let ext = out
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mp4".into());
    let dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    crate::report::ensure_dir(dir)?;
    // The encoder picks the container from the extension, so the temporary name has one.
    let tmp = crate::report::temp_path(&dir.join(format!("{stem}.{ext}")));
    let (w, h) = (scene.opts.width, scene.opts.height);
    let mut writer = VideoWriter::create(&tmp, scene.opts.fps, w, h)?;
    let mut buf = Vec::with_capacity(w * h * 3);
    let mut truth = Vec::with_capacity(scene.frames());
    progress.start(scene.frames());
    for k in 0..scene.frames() {
        truth.push(scene.render(k, &mut buf));
        writer.write(&buf)?;
        progress.advance(1);
    }
    progress.finish();
    writer.finish()?;
    commit(&tmp, out)?;
    let truth_path = dir.join(format!("{stem}.truth.csv"));
    write_atomic(&truth_path, |f| {
        writeln!(
            f,
            "t_s,frame,x_px,y_px,diameter_px,t_exposed_s,held,visible,camera_dx_px,camera_dy_px,camera_roll_deg"
        )?;
        for t in &truth {
            writeln!(
                f,
                "{:.9},{},{:.4},{:.4},{:.4},{:.9},{},{:.2},{:.4},{:.4},{:.5}",
                t.t_s,
                t.frame,
                t.x_px,
                t.y_px,
                t.diameter_px,
                t.t_exposed_s,
                u8::from(t.held),
                t.visible,
                t.camera_dx_px,
                t.camera_dy_px,
                t.camera_roll_deg
            )?;
        }
        Ok(())
    })?;
    let impacts_path = dir.join(format!("{stem}.impacts.csv"));
    write_atomic(&impacts_path, |f| {
        writeln!(f, "time_s,r,alpha_rad")?;
        for (j, t) in scene.motion.jumps().iter().zip(scene.impact_times()) {
            let c = &scene.example.plant.constraints[j.constraint];
            writeln!(
                f,
                "{:.9},{},{}",
                t,
                c.restitution,
                c.alpha_rad.unwrap_or(0.0)
            )?;
        }
        Ok(())
    })?;
    let mut written = vec![out.to_path_buf(), truth_path, impacts_path];
    if scene.opts.write_audio {
        let wav = dir.join(format!("{stem}.wav"));
        let tmp = crate::report::temp_path(&wav);
        crate::audio::synth::write_wav(&tmp, &scene.sound(48_000), 48_000).map_err(|e| {
            crate::error::Error::Write {
                path: wav.display().to_string(),
                source: e,
            }
        })?;
        commit(&tmp, &wav)?;
        written.push(wav);
    }
    let camera_path = dir.join(format!("{stem}.camera.json"));
    let camera = serde_json::json!({
        "example": scene.opts.example.as_str(),
        "fps": scene.opts.fps,
        "width_px": w,
        "height_px": h,
        "px_per_m": scene.px_per_m,
        "origin_px": [scene.origin_px.0, scene.origin_px.1],
        "ball_diameter_m": scene.opts.ball_diameter_m,
        "ball_diameter_px": scene.diameter_px(),
        "ball_color_bgr": scene.opts.ball_color,
        "exposure_fraction": scene.opts.exposure,
        "readout_ms": scene.opts.readout_s * 1e3,
        "readout_axis": scene.opts.readout_axis.label(),
        "noise_grey_levels": scene.opts.noise,
        "clutter": scene.opts.clutter,
        "duration_s": scene.opts.duration_s,
        "seed": scene.opts.seed,
        "frames": scene.frames(),
        "surface_alpha_rad": scene.example.plant.constraints.first().and_then(|c| c.alpha_rad),
        "restitution": scene.example.plant.constraints.first().map(|c| c.restitution),
        "drop": scene.opts.drop.map(|d| serde_json::json!({"alpha_rad": d.alpha_rad, "restitution": d.restitution, "height_m": d.height_m, "vx_mps": d.vx_mps})),
        "clap_at_s": scene.opts.clap_at_s,
        "terminal_speed_mps": scene.opts.terminal_speed_mps,
        "phone": {
            "hold_s": scene.opts.phone.hold_s,
            "arm_at_s": scene.opts.phone.arm_at_s,
            "floor_at_edge": scene.opts.phone.floor_at_edge,
            "light_wall": scene.opts.phone.light_wall,
            "doubled": scene.opts.phone.doubled,
            "auto_exposure": scene.opts.phone.auto_exposure,
            "outdoor_sound": scene.opts.phone.outdoor_sound,
            "odd_exposure": scene.opts.phone.odd_exposure.map(|(k, f)| serde_json::json!({"frame": k, "fraction": f})),
            "late_frame": scene.opts.phone.late_frame.map(|(k, s)| serde_json::json!({"frame": k, "late_ms": 1e3 * s})),
            "mic_distance_m": scene.opts.phone.mic_distance_m,
            "shake_px": scene.opts.phone.shake_px,
            "roll_deg": scene.opts.phone.roll_deg,
            "room": scene.opts.phone.room,
        },
    });
    write_atomic(&camera_path, |f| {
        writeln!(
            f,
            "{}",
            serde_json::to_string_pretty(&camera).unwrap_or_default()
        )
    })?;
    written.push(camera_path);
    Ok(written)
}
