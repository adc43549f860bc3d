//! Spring forces evaluated on rayon's pool are bitwise identical to the sequential loop,
//! whatever the number of blocks (threads): each particle receives the same terms in spring
//! order (see `force/spring_kernel.rs`). Oracle: the sequential evaluation of the same set.
#![cfg(feature = "rayon")]

use stiff::force::{EvalContext, Force, HookeanSpring, HookeanSprings, Parallelism};

/// A scrambled spring network: `m` springs among `n` particles in random order (short runs
/// per block), with damping, at a random state.
fn network(n: usize, m: usize, seed: u64) -> (Vec<HookeanSpring>, Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let mut s = seed;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let x: Vec<[f64; 3]> = (0..n).map(|_| [next(), next(), next()]).collect();
    let v: Vec<[f64; 3]> = (0..n).map(|_| [next() - 0.5, next() - 0.5, next() - 0.5]).collect();
    let springs = (0..m)
        .map(|_| {
            let i = (next() * n as f64) as usize % n;
            let j = (i + 1 + (next() * (n - 1) as f64) as usize) % n;
            HookeanSpring { i, j, stiffness: 1e3 * (1.0 + next()), rest_length: 0.3 * next(), damping: next() }
        })
        .collect();
    (springs, x, v)
}

/// f from `add_force`, then f and f_nc from the fused evaluation.
type Forces = (Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<[f64; 3]>);

fn evaluate(set: &HookeanSprings, x: &[[f64; 3]], v: &[[f64; 3]]) -> Forces {
    let masses = vec![1.0; x.len()];
    let ctx = EvalContext { t: 0.0, x, v, masses: &masses };
    // Non-zero starting values: the kernel adds to what is there.
    let mut f = vec![[0.25; 3]; x.len()];
    Force::<3>::add_force(set, &ctx, &mut f);
    let (mut g, mut g_nc) = (vec![[0.25; 3]; x.len()], vec![[-0.5; 3]; x.len()]);
    Force::<3>::add_force_and_nonconservative(set, &ctx, &mut g, &mut g_nc);
    (f, g, g_nc)
}

#[test]
fn parallel_spring_forces_are_bitwise_sequential() {
    for (n, m, seed) in [(50, 400, 1), (1000, 5000, 2), (3000, 9000, 3)] {
        let (springs, x, v) = network(n, m, seed);
        let seq = HookeanSprings::from_springs(springs.clone()).with_parallelism(Parallelism::Sequential);
        let expected = evaluate(&seq, &x, &v);
        // The fused evaluation adds to f exactly what add_force adds.
        assert!(expected.0 == expected.1);
        for threads in [1, 2, 3, 4, 7] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let par = HookeanSprings::from_springs(springs.clone())
                .with_parallelism(Parallelism::Rayon)
                .with_parallel_threshold(0);
            let got = pool.install(|| evaluate(&par, &x, &v));
            assert!(got == expected, "n = {n}, {m} springs, {threads} threads: parallel forces differ");
        }
    }
}

#[test]
fn a_changed_spring_set_is_repacked() {
    // The packed copy follows `springs_mut`, `add` and particle-count changes.
    let (springs, x, v) = network(200, 800, 4);
    let mut set = HookeanSprings::from_springs(springs).with_parallel_threshold(0);
    let before = evaluate(&set, &x, &v);
    set.springs_mut()[3].stiffness *= 2.0;
    let after = evaluate(&set, &x, &v);
    assert!(before.0 != after.0);
    let reference = HookeanSprings::from_springs(set.springs().to_vec()).with_parallelism(Parallelism::Sequential);
    assert!(evaluate(&reference, &x, &v) == after);
    set.add(HookeanSpring { i: 0, j: 1, stiffness: 10.0, rest_length: 0.0, damping: 0.0 });
    let reference = HookeanSprings::from_springs(set.springs().to_vec()).with_parallelism(Parallelism::Sequential);
    assert!(evaluate(&reference, &x, &v) == evaluate(&set, &x, &v));
}
