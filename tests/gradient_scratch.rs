use stiff::gradient::*;
use stiff::prelude::*;

fn chain() -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    let n = 5;
    let pin = sys.add_pinned([0.0, 0.0]).unwrap();
    let mut prev = pin;
    let mut springs = HookeanSprings::new();
    for i in 1..n {
        let p = sys.add_particle([0.3 * i as f64, 0.05 * i as f64], [0.0, 0.1 * i as f64], 0.1 + 0.02 * i as f64).unwrap();
        springs.add(HookeanSpring { i: prev, j: p, stiffness: 200.0, rest_length: 0.28, damping: 0.8 });
        prev = p;
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::earth_2d())).unwrap();
    sys.add_force(Box::new(Drag::new(0.05))).unwrap();
    sys
}

#[test]
fn scratch() {
    for scheme in GradientScheme::ALL {
        let mut sys = chain();
        let run = GradientRun::new(scheme, 0.02, 20);
        let states = run_states(&mut sys, &run).unwrap();
        let frames: Vec<TargetFrame<2>> = states
            .iter()
            .enumerate()
            .map(|(n, s)| TargetFrame {
                step: n,
                positions: s.positions().iter().map(|p| [p[0] + 0.01, p[1] - 0.02]).collect(),
                velocities: Some(s.velocities().to_vec()),
            })
            .collect();
        let targets = TrajectoryTargets::new(frames).with_velocity_weight(0.1);
        let list = vec![
            Parameter::parse("springs.stiffness", &sys).unwrap(),
            Parameter::parse("springs.damping", &sys).unwrap(),
            Parameter::parse("springs.rest_length[]", &sys).unwrap(),
            Parameter::parse("drag.coefficient", &sys).unwrap(),
            Parameter::parse("gravity.g", &sys).unwrap(),
            Parameter::parse("mass[]", &sys).unwrap(),
            Parameter::parse("x0", &sys).unwrap(),
            Parameter::parse("v0", &sys).unwrap(),
        ];
        let params = Parameters::new(&sys, &list).unwrap();
        let names = params.names();
        let adj = adjoint_gradient(&mut sys, &params, &run, &targets).unwrap();
        let fwd = forward_gradient(&mut sys, &params, &run, &targets).unwrap();
        let p0 = params.values(&sys);
        let mut worst: f64 = 0.0;
        for j in 0..params.len() {
            let eps = 1e-4 * p0[j].abs().max(1e-2);
            let mut at = |d: f64| {
                let mut p = p0.clone();
                p[j] += d;
                params.apply(&mut sys, &p).unwrap();
                let l = run_loss(&mut sys, &run, &targets).unwrap();
                params.apply(&mut sys, &p0).unwrap();
                l
            };
            let d1 = (at(eps) - at(-eps)) / (2.0 * eps);
            let d2 = (at(0.5 * eps) - at(-0.5 * eps)) / eps;
            let fd = (4.0 * d2 - d1) / 3.0;
            let rel = (adj.gradient[j] - fd).abs() / fd.abs().max(1e-12);
            let relf = (fwd.gradient[j] - adj.gradient[j]).abs() / adj.gradient[j].abs().max(1e-12);
            worst = worst.max(rel);
            println!("{scheme} {:>24} adj {:+.10e} fwd {:+.10e} fd {:+.10e} rel {rel:.2e} fwd-adj {relf:.2e}", names[j], adj.gradient[j], fwd.gradient[j], fd);
        }
        println!("{scheme}: loss {} worst {worst:.2e} stats {:?}", adj.loss, adj.stats);
    }
}
