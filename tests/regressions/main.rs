//! One module per fixed bug; each module's `//!` states the root cause.

mod auto_fixed_step_size_change;
mod bdf2_huge_step_relative_residual;
mod budget_zero_extensions_make_no_progress;
mod duplicate_key_in_a_force_typed_later;
mod halving_that_cannot_advance_time;
mod json_error_at_a_non_ascii_character;
mod long_literals_are_elided_in_errors;
mod modified_newton_on_damped_springs_runs_no_gmres;
mod newton_update_test_at_round_off;
mod quasi_newton_memory_is_bounded;
mod quasi_newton_with_pcg;
mod rejected_step_at_the_end_of_the_interval;
mod rosenbrock_fixed_step_blow_up;
mod scene_build_is_linear;
mod scene_file_reading_is_bounded;
mod scenes;
mod set_mass_resets_integrators;
mod soft_scene_default_step;
mod step_longer_than_the_run;
mod subnormal_mass_is_rejected;
mod variational_needs_rayleigh_damper;
mod vbdf_fixed_step_order_climb;
