use stiff::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // A 32×32 cloth, 1 m square, 1 kg, hanging from two corners; springs of k = 10⁶ N/m.
    let mut cloth = Cloth::new(32).stiffness(1e6).build()?;
    let mut scheme = BackwardEuler::new(NewtonOptions::default());
    let mut stats = StepStats::default();
    for _frame in 0..60 {
        stats.accumulate(&cloth.step(&mut scheme, 1.0 / 30.0)?); // 2 s at 30 frames per second
    }
    println!("{stats}");
    println!("energy: {}", cloth.energy());
    Ok(())
}
