//! ASCII PLY (Turk 1994) with the particles as vertices, springs as `edge` elements and cloth
//! cells as faces; time and obstacles in `comment` lines.

use std::fmt::Write as _;
use std::path::Path;

use super::error::FrameError;
use super::frame::Frame;
use super::topology::{Edge, FrameTopology, ObstacleShape};

/// Writes `frame` with `topology` as ASCII PLY. Numbers are written in Rust's shortest
/// round-trip form, so [`read_ply`] returns exactly the values written.
pub fn write_ply(path: &Path, frame: &Frame, topology: &FrameTopology) -> Result<(), FrameError> {
    let mut s = String::with_capacity(64 * (frame.len() + topology.edges.len()));
    s += "ply\nformat ascii 1.0\ncomment written by stiff\n";
    let _ = writeln!(s, "comment time {}", frame.time);
    for o in &topology.obstacles {
        let _ = match o {
            ObstacleShape::Plane { normal: n, point: p } => {
                writeln!(s, "comment obstacle plane {} {} {} {} {} {}", n[0], n[1], n[2], p[0], p[1], p[2])
            }
            ObstacleShape::Sphere { center: c, radius } => {
                writeln!(s, "comment obstacle sphere {} {} {} {radius}", c[0], c[1], c[2])
            }
        };
    }
    let _ = writeln!(s, "element vertex {}", frame.len());
    for p in ["x", "y", "z", "vx", "vy", "vz", "kinetic_energy"] {
        let _ = writeln!(s, "property double {p}");
    }
    s += "property uchar kind\n";
    let _ = writeln!(s, "element edge {}", topology.edges.len());
    s += "property int vertex1\nproperty int vertex2\nproperty double rest_length\nproperty double strain\n";
    let _ = writeln!(s, "element face {}", topology.faces.len());
    s += "property list uchar int vertex_indices\nend_header\n";
    for k in 0..frame.len() {
        let (x, v) = (frame.positions[k], frame.velocities[k]);
        let _ = writeln!(
            s,
            "{} {} {} {} {} {} {} {}",
            x[0], x[1], x[2], v[0], v[1], v[2], frame.kinetic_energy[k], frame.kinds[k]
        );
    }
    for (e, strain) in topology.edges.iter().zip(frame.strain.iter().chain(std::iter::repeat(&0.0))) {
        let _ = writeln!(s, "{} {} {} {strain}", e.i, e.j, e.rest_length);
    }
    for f in &topology.faces {
        let _ = write!(s, "{}", f.len());
        for i in f {
            let _ = write!(s, " {i}");
        }
        s.push('\n');
    }
    std::fs::write(path, s).map_err(FrameError::io(path))
}

struct Element {
    name: String,
    count: usize,
    properties: Vec<String>,
}

/// Reads a PLY file written by [`write_ply`] (ASCII; vertices with x, y, z and optionally vx,
/// vy, vz, kinetic_energy, kind; optional `edge` and `face` elements) into a frame and its
/// topology. Properties it does not know are skipped.
pub fn read_ply(path: &Path) -> Result<(Frame, FrameTopology), FrameError> {
    let text = std::fs::read_to_string(path).map_err(FrameError::io(path))?;
    parse_ply(path, &text)
}

/// Parses the text of a PLY file as [`read_ply`] does (`path` names it in errors), for callers
/// that read the file themselves (with a bound on its size: `crate::fit::RecordedMotion`).
pub(crate) fn parse_ply(path: &Path, text: &str) -> Result<(Frame, FrameTopology), FrameError> {
    let mut lines = text.lines().enumerate().map(|(k, l)| (k + 1, l));
    let bad = |line: usize, m: &str| FrameError::parse(path, line, m);
    match lines.next() {
        Some((_, "ply")) => {}
        _ => return Err(bad(1, "not a PLY file (no `ply` line)")),
    }
    let (mut frame, mut topology) = (Frame::default(), FrameTopology::default());
    let mut elements: Vec<Element> = Vec::new();
    let mut last = 1;
    loop {
        let Some((k, line)) = lines.next() else { return Err(bad(last, "no end_header")) };
        last = k;
        let words: Vec<&str> = line.split_whitespace().collect();
        let num = |w: Option<&&str>| -> Result<f64, FrameError> {
            w.and_then(|w| w.parse().ok()).ok_or_else(|| bad(k, "expected a number"))
        };
        match words.as_slice() {
            ["end_header"] => break,
            ["format", "ascii", _] => {}
            ["format", ..] => return Err(bad(k, "only ASCII PLY is read")),
            ["comment", "time", t] => frame.time = num(Some(t))?,
            ["comment", "obstacle", "plane", rest @ ..] if rest.len() == 6 => {
                let v: Vec<f64> = rest.iter().map(|w| num(Some(w))).collect::<Result<_, _>>()?;
                topology.obstacles.push(ObstacleShape::Plane { normal: [v[0], v[1], v[2]], point: [v[3], v[4], v[5]] });
            }
            ["comment", "obstacle", "sphere", rest @ ..] if rest.len() == 4 => {
                let v: Vec<f64> = rest.iter().map(|w| num(Some(w))).collect::<Result<_, _>>()?;
                topology.obstacles.push(ObstacleShape::Sphere { center: [v[0], v[1], v[2]], radius: v[3] });
            }
            ["comment", ..] | ["obj_info", ..] => {}
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count.parse().map_err(|_| bad(k, "element count is not a whole number"))?,
                properties: Vec::new(),
            }),
            ["property", "list", _, _, name] | ["property", _, name] => match elements.last_mut() {
                Some(e) => e.properties.push(name.to_string()),
                None => return Err(bad(k, "property before any element")),
            },
            _ => return Err(bad(k, "unexpected header line")),
        }
    }
    for element in &elements {
        for _ in 0..element.count {
            let Some((k, line)) = lines.next() else { return Err(bad(last, "fewer data lines than declared")) };
            last = k;
            let values: Vec<f64> = line
                .split_whitespace()
                .map(|w| w.parse::<f64>().map_err(|_| bad(k, "not a number")))
                .collect::<Result<_, _>>()?;
            let get =
                |name: &str| element.properties.iter().position(|p| p == name).and_then(|i| values.get(i).copied());
            let index = |v: f64| -> Result<usize, FrameError> {
                if v >= 0.0 && v.fract() == 0.0 && v < usize::MAX as f64 {
                    Ok(v as usize)
                } else {
                    Err(bad(k, "not a vertex index"))
                }
            };
            match element.name.as_str() {
                "vertex" => {
                    let x = [get("x"), get("y"), get("z")];
                    let [Some(x), Some(y), Some(z)] = x else { return Err(bad(k, "vertex without x, y, z")) };
                    frame.positions.push([x, y, z]);
                    frame.velocities.push([
                        get("vx").unwrap_or(0.0),
                        get("vy").unwrap_or(0.0),
                        get("vz").unwrap_or(0.0),
                    ]);
                    frame.kinetic_energy.push(get("kinetic_energy").unwrap_or(0.0));
                    frame.kinds.push(get("kind").map_or(0, |v| v as u8));
                }
                "edge" => {
                    let (Some(i), Some(j)) = (get("vertex1"), get("vertex2")) else {
                        return Err(bad(k, "edge without vertex1, vertex2"));
                    };
                    topology.edges.push(Edge {
                        i: index(i)?,
                        j: index(j)?,
                        rest_length: get("rest_length").unwrap_or(0.0),
                    });
                    frame.strain.push(get("strain").unwrap_or(0.0));
                }
                "face" => {
                    let count = values.first().map(|&c| index(c)).transpose()?.unwrap_or(0);
                    if values.len() != count + 1 {
                        return Err(bad(k, "face list length does not match its count"));
                    }
                    topology.faces.push(values[1..].iter().map(|&v| index(v)).collect::<Result<_, _>>()?);
                }
                _ => {}
            }
        }
    }
    let n = frame.len();
    if let Some(e) = topology.edges.iter().find(|e| e.i >= n || e.j >= n) {
        return Err(bad(last, &format!("edge {}–{} names a missing vertex (there are {n})", e.i, e.j)));
    }
    if topology.faces.iter().flatten().any(|&i| i >= n) {
        return Err(bad(last, &format!("a face names a missing vertex (there are {n})")));
    }
    Ok((frame, topology))
}
