//! `Model::assemble_system_matrix` writes A = M + c_K·K + c_D·D in one pass; it must equal the
//! same combination of the separately assembled K and D, entry by entry.

use stiff::scene::library::{hanging_cloth, ClothOptions};

#[test]
fn combined_assembly_equals_the_combination_of_k_and_d() {
    for (damping, drag, project) in [(0.0, 0.0, false), (0.0, 0.1, false), (0.7, 0.1, false), (0.7, 0.0, true)] {
        let opts = ClothOptions::default().n(6).damping(damping).drag(drag);
        let mut sys = hanging_cloth(&opts).build::<3>().unwrap().0;
        // A compressed, moving state so that every term (cross term, damping) is nonzero.
        let x: Vec<f64> =
            sys.state().positions_flat().iter().enumerate().map(|(i, c)| 0.9 * c + 1e-3 * (i % 5) as f64).collect();
        let v: Vec<f64> = (0..x.len()).map(|i| 0.1 * ((i * 7) % 11) as f64 - 0.5).collect();
        let model = sys.model_mut();
        let nnz = model.pattern().nnz();
        let (mut k, mut d, mut a) = (vec![0.0; nnz], vec![0.0; nnz], vec![0.0; nnz]);
        model.assemble_jacobians(0.0, &x, &v, &mut k, Some(&mut d), project);
        let (h, alpha, beta) = (1.0 / 30.0, 1.0, 1.0);
        let with_d = model.assemble_system_matrix(0.0, (&x, &v), &mut a, (-beta * h * h, -alpha * h), project);
        assert_eq!(with_d, damping != 0.0 || drag != 0.0, "D is assembled exactly when a force depends on v");
        let mut expected: Vec<f64> = k.iter().zip(&d).map(|(k, d)| -beta * h * h * k - alpha * h * d).collect();
        let diagonal = model.pattern().diagonal_slots().to_vec();
        for (dof, &slot) in diagonal.iter().enumerate() {
            expected[slot] += model.dof_mass(dof);
        }
        let scale = expected.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        for (slot, (got, want)) in a.iter().zip(&expected).enumerate() {
            // Same terms summed in a different order: a few ulps of the largest entry.
            assert!((got - want).abs() <= 8.0 * f64::EPSILON * scale, "slot {slot}: {got} vs {want}");
        }
    }
}
