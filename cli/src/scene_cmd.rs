//! `stiff scene NAME [options]`: writes a standard scene as JSON to stdout.

use std::io::Write;

use clap::{Args, Subcommand};
use stiff::scene::library::{
    cloth_drape, hanging_cloth, jelly_cube, oscillator_bank, stiff_chain, BankOptions, ChainOptions, ClothOptions,
    DrapeOptions, JellyOptions,
};
use stiff::scene::{available_memory, write_pretty, SceneFile, SceneSize, SizeError};

use crate::error::CliError;
use crate::run::{non_negative, positive, RunOverrides};

/// A whole number no smaller than `min`.
fn at_least(min: usize) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync + 'static {
    move |s| match s.parse::<usize>() {
        Ok(n) if n >= min => Ok(n),
        Ok(n) => Err(format!("{n} is below the minimum {min}")),
        Err(e) => Err(format!("`{s}` is not a whole number: {e}")),
    }
}

/// Three finite numbers separated by commas.
fn vector3(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [x, y, z] = parts.as_slice() else {
        return Err(format!("`{s}` is not three comma-separated numbers"));
    };
    let num = |t: &str| match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("`{t}` is not a finite number")),
    };
    Ok([num(x)?, num(y)?, num(z)?])
}

/// 2 or 3.
fn dimension(s: &str) -> Result<usize, String> {
    match s {
        "2" => Ok(2),
        "3" => Ok(3),
        _ => Err(format!("`{s}` is not a supported dimension (2 or 3)")),
    }
}

/// Arguments of `stiff scene`.
#[derive(Args)]
pub struct SceneArgs {
    #[command(subcommand)]
    kind: SceneKind,
}

#[derive(Subcommand)]
enum SceneKind {
    /// Hanging cloth: n×n grid, 1 m square, 1 kg, two corners pinned, structural/shear/bend springs.
    #[command(allow_negative_numbers = true)]
    Cloth(ClothArgs),
    /// Stiff chain: n particles along +x, first pinned, under gravity.
    #[command(allow_negative_numbers = true)]
    Chain(ChainArgs),
    /// Jelly cube: a spinning m×m×m lattice with edge and diagonal springs, falling freely.
    #[command(allow_negative_numbers = true)]
    Jelly(JellyArgs),
    /// Linear oscillator bank: anchored oscillators with log-spaced frequencies (exact solution known).
    #[command(allow_negative_numbers = true)]
    Bank(BankArgs),
    /// Cloth drape: a free n×n cloth dropped onto a sphere lying on the ground (smooth contact).
    Drape(DrapeArgs),
}

#[derive(Args)]
struct DrapeArgs {
    /// Particles per side.
    #[arg(long, default_value_t = DrapeOptions::default().n, value_parser = at_least(2))]
    n: usize,
    /// Structural and shear stiffness in N/m (bend springs get a tenth).
    #[arg(long, default_value_t = DrapeOptions::default().stiffness, value_parser = non_negative)]
    stiffness: f64,
    /// Radius of the sphere in m (0: the ground only).
    #[arg(long = "sphere-radius", default_value_t = DrapeOptions::default().sphere_radius, value_parser = non_negative)]
    sphere_radius: f64,
    /// Height of the cloth above the ground at t = 0 in m.
    #[arg(long, default_value_t = DrapeOptions::default().height, value_parser = positive)]
    height: f64,
    /// Contact penalty stiffness in N/m.
    #[arg(long = "contact-stiffness", default_value_t = DrapeOptions::default().contact_stiffness, value_parser = non_negative)]
    contact_stiffness: f64,
    #[command(flatten)]
    run: RunOverrides,
}

#[derive(Args)]
struct ClothArgs {
    /// Particles per side.
    #[arg(long, default_value_t = ClothOptions::default().n, value_parser = at_least(2))]
    n: usize,
    /// Structural and shear stiffness in N/m (bend springs get a tenth).
    #[arg(long, default_value_t = ClothOptions::default().stiffness, value_parser = non_negative)]
    stiffness: f64,
    /// Along-spring damping in N·s/m.
    #[arg(long, default_value_t = ClothOptions::default().damping, value_parser = non_negative)]
    damping: f64,
    /// Total drag coefficient in kg/s, spread over the particles.
    #[arg(long, default_value_t = ClothOptions::default().drag, value_parser = non_negative)]
    drag: f64,
    /// Total mass in kg.
    #[arg(long, default_value_t = ClothOptions::default().mass, value_parser = positive)]
    mass: f64,
    #[command(flatten)]
    run: RunOverrides,
}

#[derive(Args)]
struct ChainArgs {
    /// Number of particles (the pinned one included).
    #[arg(long, default_value_t = ChainOptions::default().n, value_parser = at_least(2))]
    n: usize,
    /// Spring stiffness in N/m.
    #[arg(long, default_value_t = ChainOptions::default().stiffness, value_parser = non_negative)]
    stiffness: f64,
    /// Along-spring damping in N·s/m.
    #[arg(long, default_value_t = ChainOptions::default().damping, value_parser = non_negative)]
    damping: f64,
    /// Total length in m.
    #[arg(long, default_value_t = ChainOptions::default().length, value_parser = positive)]
    length: f64,
    /// Total mass in kg.
    #[arg(long, default_value_t = ChainOptions::default().mass, value_parser = positive)]
    mass: f64,
    /// Dimension of the space.
    #[arg(long, default_value_t = ChainOptions::default().dimension, value_parser = dimension)]
    dimension: usize,
    #[command(flatten)]
    run: RunOverrides,
}

#[derive(Args)]
struct JellyArgs {
    /// Particles per edge.
    #[arg(long, default_value_t = JellyOptions::default().m, value_parser = at_least(2))]
    n: usize,
    /// Stiffness of every spring in N/m.
    #[arg(long, default_value_t = JellyOptions::default().stiffness, value_parser = non_negative)]
    stiffness: f64,
    /// Along-spring damping in N·s/m.
    #[arg(long, default_value_t = JellyOptions::default().damping, value_parser = non_negative)]
    damping: f64,
    /// Initial angular velocity in rad/s, as `x,y,z` [default: 1,2,4].
    #[arg(long, value_name = "X,Y,Z", value_parser = vector3, allow_hyphen_values = true)]
    spin: Option<[f64; 3]>,
    #[command(flatten)]
    run: RunOverrides,
}

#[derive(Args)]
struct BankArgs {
    /// Number of oscillators.
    #[arg(long, default_value_t = BankOptions::default().n, value_parser = at_least(1))]
    n: usize,
    /// Dimension of the space.
    #[arg(long, default_value_t = BankOptions::default().dimension, value_parser = dimension)]
    dimension: usize,
    /// Lowest angular frequency in rad/s.
    #[arg(long = "omega-min", default_value_t = BankOptions::default().omega_min, value_parser = positive)]
    omega_min: f64,
    /// Highest angular frequency in rad/s.
    #[arg(long = "omega-max", default_value_t = BankOptions::default().omega_max, value_parser = positive)]
    omega_max: f64,
    #[command(flatten)]
    run: RunOverrides,
}

/// The size of the scene the arguments ask for, checked for overflow.
fn size(kind: &SceneKind) -> Result<SceneSize, SizeError> {
    let overflow = |what, value| SizeError::Overflow { what, parameter: "--n", value };
    match kind {
        SceneKind::Cloth(a) => ClothOptions::default().n(a.n).size().ok_or(overflow("cloth", a.n)),
        SceneKind::Chain(a) => ChainOptions::default().n(a.n).size().ok_or(overflow("chain", a.n)),
        SceneKind::Jelly(a) => JellyOptions::default().m(a.n).size().ok_or(overflow("jelly", a.n)),
        SceneKind::Bank(a) => BankOptions::default().n(a.n).size().ok_or(overflow("bank", a.n)),
        SceneKind::Drape(a) => ClothOptions::default().n(a.n).size().ok_or(overflow("drape", a.n)),
    }
}

/// Builds the scene the arguments ask for.
fn generate(kind: &SceneKind) -> SceneFile {
    let (mut scene, run) = match kind {
        SceneKind::Cloth(a) => {
            let opts =
                ClothOptions::default().n(a.n).stiffness(a.stiffness).damping(a.damping).drag(a.drag).mass(a.mass);
            (hanging_cloth(&opts), &a.run)
        }
        SceneKind::Chain(a) => {
            let opts = ChainOptions::default()
                .n(a.n)
                .stiffness(a.stiffness)
                .damping(a.damping)
                .length(a.length)
                .mass(a.mass)
                .dimension(a.dimension);
            (stiff_chain(&opts), &a.run)
        }
        SceneKind::Jelly(a) => {
            let d = JellyOptions::default();
            let spin = a.spin.unwrap_or(d.spin);
            let opts = d.m(a.n).stiffness(a.stiffness).damping(a.damping).spin(spin);
            (jelly_cube(&opts), &a.run)
        }
        SceneKind::Bank(a) => {
            let opts =
                BankOptions::default().n(a.n).dimension(a.dimension).omega_min(a.omega_min).omega_max(a.omega_max);
            (oscillator_bank(&opts), &a.run)
        }
        SceneKind::Drape(a) => {
            let opts = DrapeOptions::default()
                .n(a.n)
                .stiffness(a.stiffness)
                .sphere_radius(a.sphere_radius)
                .height(a.height)
                .contact_stiffness(a.contact_stiffness);
            (cloth_drape(&opts), &a.run)
        }
    };
    run.apply(&mut scene.run);
    scene
}

/// `stiff scene`: checks the size against the memory available, generates the scene, checks
/// that it builds, and streams it to stdout.
pub fn scene(args: &SceneArgs) -> Result<(), CliError> {
    size(&args.kind)?.check(available_memory())?;
    let scene = generate(&args.kind);
    // A scene the builder rejects (e.g. a stiffness that is not finite) is not written.
    drop(scene.build_dyn().map_err(CliError::Generated)?);
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::with_capacity(1 << 16, stdout.lock());
    match write_pretty(&mut out, &scene).map_err(std::io::Error::from).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) => Err(CliError::stdout(e)),
    }
}
