//! `dt` = 1e7 with `t_end` = 1 took zero steps (the remaining time was within the landing
//! slack of one step), wrote the t = 0 state and exited 0. A run's last step is shortened to
//! land on t_end, never lengthened, so a step longer than the whole run is now an error of
//! the run section.

use stiff::scene::{load_str, SceneErrorKind};

fn scene(dt: &str, t_end: &str) -> String {
    format!(
        r#"{{"dimension": 2, "particles": [{{"position": [0, 0], "mass": 1}}],
  "run": {{"integrator": "rk4", "dt": {dt}, "t_end": {t_end}}}}}"#
    )
}

#[test]
fn dt_above_t_end_is_rejected_and_dt_equal_to_t_end_is_one_step() {
    let err = load_str(&scene("1e7", "1")).err().expect("rejected");
    assert!(
        matches!(*err.kind(), SceneErrorKind::StepLongerThanRun { dt, t_end } if dt == 1e7 && t_end == 1.0),
        "{err}"
    );
    assert_eq!(err.path().to_string(), "run.dt");
    assert_eq!(err.location().map(|l| l.line), Some(2), "{err}");
    let ok = load_str(&scene("0.5", "0.5")).unwrap();
    let stiff::scene::DynScene::Two(mut sys, run) = ok else { panic!("2D") };
    let mut integrator = run.integrator.build::<2>();
    let stats = sys.run_until(integrator.as_mut(), run.dt, run.t_end, |_, _| {}).unwrap();
    assert_eq!((stats.steps, sys.time()), (1, 0.5));
}
