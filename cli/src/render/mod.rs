//! `stiff render DIR|SCENE --out frames/ [--gif anim.gif]`: pictures of a simulation without
//! outside tools.
//!
//! From a frames directory (`stiff run SCENE --frames DIR`, read back from its PLY files) or
//! straight from a scene file or a standard scene's name (run here at `--fps` frames per
//! simulated second; `stiff render drape --gif drape.gif` is the README's animation), every frame is
//! drawn with one fixed perspective camera ([`draw::framing_box`]): contact obstacles (a
//! checkered ground, shaded spheres), cloth cells as flat-shaded faces, springs as lines
//! coloured by strain (red stretched, blue compressed, saturating at `--strain-scale`), pinned
//! particles as black squares, kinematic ones green; the caption uses an embedded bitmap font.
//! Frames go to `--out` as indexed PNGs (`frame_NNNNN.png`) and/or into an animated GIF.
//! `--compare NAME` runs the scene again with another integrator at the same step and draws the
//! runs side by side; a run that blows up (its energy rises above the suite's stability bound,
//! or a step fails) is captioned so, drawn a few frames on and then held;
//! `--plot energy.svg` draws their energy balances against time.

mod camera;
mod canvas;
mod draw;
mod encode;
mod font;
mod palette;

use std::path::{Path, PathBuf};

use clap::Args;
use plotters::style::RGBColor;
use stiff::frames::{read_ply, Frame, FrameTopology};
use stiff::integrator::IntegratorKind;
use stiff::scene::library::StandardScene;
use stiff::scene::{DynScene, RunSettings, SceneFile};
use stiff::system::{EnergyReport, ParticleSystem};

use crate::energy_plot::{self, Curve};
use crate::error::CliError;
use crate::progress::Progress;
use crate::record::FrameClock;
use crate::run::{integrator_parser, positive, RunOverrides};

/// Arguments of `stiff render`.
#[derive(Args, Clone, Debug)]
pub struct RenderArgs {
    /// A frames directory (from `stiff run --frames DIR`), a scene file (.json) to run, or the
    /// name of a standard scene (`drape`, `cloth`, … as `stiff scene NAME` writes it).
    pub input: PathBuf,
    /// Write one PNG per frame into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write an animated GIF.
    #[arg(long, value_name = "FILE.gif")]
    pub gif: Option<PathBuf>,
    /// Width of one picture in pixels.
    #[arg(long, default_value_t = 480, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub width: u32,
    /// Height of one picture in pixels.
    #[arg(long, default_value_t = 360, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub height: u32,
    /// Frames per second of simulated time when running a scene; also the GIF's playback rate.
    #[arg(long, value_name = "F", default_value_t = 30.0, value_parser = positive)]
    pub fps: f64,
    /// Strain at which the spring colour saturates.
    #[arg(long = "strain-scale", value_name = "S", default_value_t = 0.01, value_parser = positive)]
    pub strain_scale: f64,
    /// Line width in pixels.
    #[arg(long = "line-width", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=8))]
    pub line_width: u32,
    /// Draw every k-th frame only (smaller GIFs).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub every: u32,
    /// Scene input: also run this integrator at the same step and draw the runs side by side
    /// (repeatable).
    #[arg(long, value_name = "NAME", value_parser = integrator_parser())]
    pub compare: Vec<IntegratorKind>,
    /// Scene input: plot the runs' energy balance against time (SVG).
    #[arg(long, value_name = "energy.svg")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub overrides: RunOverrides,
}

/// The frames of one run and what became of it.
struct Run {
    label: String,
    frames: Vec<Frame>,
    energy: Vec<(f64, EnergyReport)>,
    /// (time, reason) of a failed step.
    failed: Option<(f64, String)>,
}

fn simulate<const D: usize>(
    mut sys: ParticleSystem<D>,
    run: &RunSettings,
    kind: IntegratorKind,
    topology: &FrameTopology,
    fps: f64,
) -> Run {
    let mut integrator = kind.build::<D>();
    let mut clock = FrameClock::new(1.0 / fps);
    let mut out = Run { label: kind.name().into(), frames: Vec::new(), energy: Vec::new(), failed: None };
    let mut progress = Progress::new((run.t_end / run.dt).ceil() as u64);
    let sample = |sys: &mut ParticleSystem<D>, out: &mut Run| out.energy.push((sys.time(), sys.energy()));
    // Blown up: the suite's instability criterion (stiff::bench::stability), K + U − W above
    // its start by more than the energy scale S. The run goes on for a few frames to show it.
    let scale = stiff::bench::stability::energy_scale(&mut sys);
    let e0 = sys.energy().mechanical();
    let mut frames_after = None;
    clock.due(0.0);
    out.frames.push(Frame::of_system(&sys, topology));
    sample(&mut sys, &mut out);
    while sys.time() < run.t_end - 1e-6 * run.dt && frames_after.is_none_or(|n| n < BLOW_UP_FRAMES) {
        let h = run.dt.min(run.t_end - sys.time());
        if let Err(e) = sys.step(integrator.as_mut(), h) {
            if out.failed.is_none() {
                out.failed = Some((sys.time(), e.to_string()));
            }
            break;
        }
        progress.step(sys.time());
        sample(&mut sys, &mut out);
        let e = out.energy.last().map_or(0.0, |(_, e)| e.mechanical() - e.external_work);
        if out.failed.is_none() && (e - e0 > scale || !e.is_finite()) {
            out.failed =
                Some((sys.time(), format!("blew up: the energy rose by {:.1e} × its scale S", (e - e0) / scale)));
            frames_after = Some(0);
        }
        if clock.due(sys.time()) {
            out.frames.push(Frame::of_system(&sys, topology));
            frames_after = frames_after.map(|n| n + 1);
        }
    }
    progress.finish();
    out
}

/// Frames drawn after a run is found to blow up.
const BLOW_UP_FRAMES: usize = 3;

fn run_scene(args: &RenderArgs) -> Result<(Vec<Run>, FrameTopology, RunSettings), CliError> {
    let file = &args.input;
    let scene_error = |source| CliError::Scene { file: file.clone(), source };
    let standard = file.to_str().and_then(StandardScene::from_name).filter(|_| !file.exists());
    let text = match standard {
        Some(kind) => kind.scene(None).to_json_string(),
        None => stiff::scene::read_scene_text(file, stiff::scene::DEFAULT_MAX_SCENE_BYTES).map_err(scene_error)?,
    };
    let mut scene = SceneFile::from_json_str(&text).map_err(scene_error)?;
    args.overrides.apply(&mut scene.run);
    let topology = FrameTopology::of_scene(&scene);
    let settings = scene.build_dyn().map_err(|e| scene_error(e.locate_in(&text)))?.run_settings().to_owned();
    let kinds = std::iter::once(settings.integrator).chain(args.compare.iter().copied());
    let mut runs = Vec::new();
    for kind in kinds {
        let built = scene.build_dyn().map_err(|e| scene_error(e.locate_in(&text)))?;
        eprintln!(
            "running {} with {} at h = {} s to t = {} s",
            file.display(),
            kind.name(),
            settings.dt,
            settings.t_end
        );
        runs.push(match built {
            DynScene::Two(sys, run) => simulate(sys, &run, kind, &topology, args.fps),
            DynScene::Three(sys, run) => simulate(sys, &run, kind, &topology, args.fps),
        });
    }
    Ok((runs, topology, settings))
}

fn read_dir(dir: &Path) -> Result<(Vec<Run>, FrameTopology), CliError> {
    let entries = std::fs::read_dir(dir).map_err(|source| CliError::Frames {
        source: stiff::frames::FrameError::Io { file: dir.to_path_buf(), source },
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| x == "ply")
                && p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("frame_"))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(CliError::Plot {
            message: format!(
                "{}: no frame_*.ply files (write them with `stiff run SCENE --frames DIR`)",
                dir.display()
            ),
        });
    }
    let mut frames = Vec::with_capacity(files.len());
    let mut topology = FrameTopology::default();
    for (k, f) in files.iter().enumerate() {
        let (frame, t) = read_ply(f)?;
        if k == 0 {
            topology = t;
        }
        frames.push(frame);
    }
    let label = dir.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    Ok((vec![Run { label, frames, energy: Vec::new(), failed: None }], topology))
}

/// Runs `stiff render`.
pub fn render(args: &RenderArgs) -> Result<(), CliError> {
    if args.out.is_none() && args.gif.is_none() && args.plot.is_none() {
        return Err(CliError::Plot { message: "nothing to write: give --out DIR, --gif FILE or --plot FILE".into() });
    }
    let (runs, topology, settings) = if args.input.is_dir() {
        let (runs, topology) = read_dir(&args.input)?;
        (runs, topology, None)
    } else {
        let (runs, topology, settings) = run_scene(args)?;
        (runs, topology, Some(settings))
    };
    let all: Vec<&Frame> = runs.iter().flat_map(|r| r.frames.iter()).collect();
    let Some((lo, hi)) = draw::framing_box(&all, &topology.obstacles) else {
        return Err(CliError::Plot { message: "no finite particle position to frame".into() });
    };
    let (w, h) = (args.width as usize, args.height as usize);
    let cam = draw::camera_for(lo, hi, w, h);
    let style = draw::Style {
        strain_scale: args.strain_scale,
        line_width: args.line_width as usize,
        text_scale: if h >= 300 { 2 } else { 1 },
    };
    let count = runs.iter().map(|r| r.frames.len()).max().unwrap_or(0);
    let panels = runs.len();
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|e| CliError::Write { file: dir.clone(), source: e })?;
    }
    let delay = ((100.0 * args.every as f64 / args.fps).round() as u16).max(2);
    let mut gif = match &args.gif {
        Some(p) => Some(encode::Gif::create(p, w * panels, h, delay)?),
        None => None,
    };
    let shown: Vec<usize> = (0..count).step_by(args.every as usize).chain(std::iter::once(count - 1)).collect();
    let mut shown = shown;
    shown.dedup();
    for (n, &k) in shown.iter().enumerate() {
        let mut picture = canvas::Canvas::new(w * panels, h);
        for (p, run) in runs.iter().enumerate() {
            let frame = &run.frames[k.min(run.frames.len() - 1)];
            let mut caption = vec![run.label.clone()];
            if let Some(s) = &settings {
                caption[0] += &format!("  h = {:.4} s", s.dt);
            }
            caption.push(format!("t = {:.2} s", frame.time));
            if let Some((t, _)) = &run.failed {
                if frame.time >= *t - 1e-9 {
                    caption.push(format!("blew up at t = {t:.3} s"));
                }
            }
            let panel = draw::draw(frame, &topology, &cam, &style, &caption);
            picture.blit(&panel, p * w, 0);
            if p > 0 {
                picture.vertical(p * w, palette::FRAME);
            }
        }
        if let Some(dir) = &args.out {
            encode::write_png(&dir.join(format!("frame_{n:05}.png")), &picture)?;
        }
        if let Some(g) = &mut gif {
            g.push(&picture, if n + 1 == shown.len() { 30 } else { 1 })?;
        }
    }
    if let Some(path) = &args.plot {
        plot_runs(path, &runs, settings.as_ref())?;
    }
    for r in &runs {
        if let Some((t, why)) = &r.failed {
            eprintln!("{}: stopped at t = {t} s: {why}", r.label);
        }
    }
    let mut wrote = vec![format!("{} frames", shown.len())];
    if let Some(d) = &args.out {
        wrote.push(format!("PNGs in {}", d.display()));
    }
    if let Some(g) = &args.gif {
        wrote.push(format!("{} ({} bytes)", g.display(), std::fs::metadata(g).map_or(0, |m| m.len())));
    }
    if let Some(p) = &args.plot {
        wrote.push(p.display().to_string());
    }
    eprintln!("wrote {}", wrote.join(", "));
    Ok(())
}

const COLORS: [RGBColor; 4] =
    [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189)];

fn plot_runs(path: &Path, runs: &[Run], settings: Option<&RunSettings>) -> Result<(), CliError> {
    let curves: Vec<Curve> = runs
        .iter()
        .enumerate()
        .flat_map(|(k, r)| {
            let color = COLORS[k % COLORS.len()];
            let ended_at = r.failed.as_ref().map(|f| f.0);
            [
                Curve {
                    label: format!("{}: balance K + U + dissipated", r.label),
                    points: r.energy.iter().map(|(t, e)| (*t, e.balance())).collect(),
                    color,
                    ended_at,
                },
                Curve {
                    label: format!("{}: K + U", r.label),
                    points: r.energy.iter().map(|(t, e)| (*t, e.mechanical())).collect(),
                    color: RGBColor(color.0 / 2 + 127, color.1 / 2 + 127, color.2 / 2 + 127),
                    ended_at,
                },
            ]
        })
        .collect();
    let t_end = settings.map_or(1.0, |s| s.t_end);
    let title = match settings {
        Some(s) => format!("energy at h = {:.4} s", s.dt),
        None => "energy".into(),
    };
    energy_plot::draw(path, &title, "energy (J)", t_end, &curves).map_err(|message| CliError::Plot { message })
}

#[cfg(test)]
mod tests {
    use super::*;
    use stiff::scene::library::{hanging_cloth, ClothOptions};

    /// A PNG of a small cloth, read back: at the projection of every spring's midpoint (or a
    /// neighbouring pixel: a 1 px line lands within half a pixel of it) the colour is one of
    /// the strain colour map's, and the cloth's faces and the background are there too.
    #[test]
    fn png_of_a_small_cloth_has_spring_colours_where_springs_project() {
        let scene = hanging_cloth(&ClothOptions::default().n(4));
        let topology = FrameTopology::of_scene(&scene);
        let (sys, _) = scene.build::<3>().unwrap();
        let frame = Frame::of_system(&sys, &topology);
        let (lo, hi) = draw::framing_box(&[&frame], &topology.obstacles).unwrap();
        let cam = draw::camera_for(lo, hi, 160, 120);
        let style = draw::Style { strain_scale: 0.01, line_width: 1, text_scale: 1 };
        let canvas = draw::draw(&frame, &topology, &cam, &style, &["T = 0".into()]);
        let dir = std::env::temp_dir().join(format!("stiff-render-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("cloth.png");
        encode::write_png(&path, &canvas).unwrap();

        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut pixels).unwrap();
        assert_eq!((info.width, info.height, info.color_type), (160, 120, png::ColorType::Indexed));
        let rgb = palette::rgb();
        let at = |x: i64, y: i64| rgb[pixels[(y as usize) * 160 + x as usize] as usize];
        let strain_colours: Vec<[u8; 3]> =
            (0..palette::STRAIN_LEVELS).map(|k| rgb[(palette::STRAIN + k) as usize]).collect();
        for e in &topology.edges {
            let (a, b) = (frame.positions[e.i], frame.positions[e.j]);
            let mid: [f64; 3] = std::array::from_fn(|k| 0.5 * (a[k] + b[k]));
            let (x, y, _) = cam.project(&mid).unwrap();
            let near = (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (x as i64 + dx, y as i64 + dy)));
            assert!(
                near.into_iter().any(|(x, y)| strain_colours.contains(&at(x, y))),
                "spring {}–{}: no spring colour near ({x:.1}, {y:.1})",
                e.i,
                e.j
            );
        }
        // At rest length every spring has the unstrained colour.
        let grey = rgb[palette::strain(0.0, 0.01) as usize];
        assert!(pixels.iter().filter(|&&p| rgb[p as usize] == grey).count() > 100);
        assert!(pixels.contains(&palette::BACKGROUND), "background");
        assert!(pixels.iter().any(|&p| (palette::CLOTH..palette::CLOTH + palette::SHADES).contains(&p)), "faces");
        assert!(pixels.contains(&palette::INK), "pinned corners and caption");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
