//! Highway driving: MMP recovers each driver's style (feature expectations within 10 %), the
//! good driver collides less, and the command renders both.

use mmp::highway::{Driver, Highway};
use mmp::learn::qp::QpParams;
use mmp::learn::Bounds;

#[test]
fn learned_rewards_reproduce_each_driving_style() {
    for seed in 1..=4 {
        styles(seed);
    }
}

fn styles(seed: u64) {
    let road = Highway::new(20, 0.1, seed).unwrap();
    let mut mus = Vec::new();
    for driver in [Driver::Good, Driver::Bad] {
        let ex = road.example(&road.demos(driver, 8, 60, seed ^ 77));
        let fit = QpParams {
            lambda: 0.01,
            ..Default::default()
        }
        .fit(std::slice::from_ref(&ex), &Bounds::free(8))
        .unwrap();
        let (_, learned) = road.drive(&fit.weights);
        let (_, expert) = road.drive(&driver.weights());
        let gap = learned
            .iter()
            .zip(&expert)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
            / expert.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(
            gap < 0.10,
            "seed {seed}, {driver:?}: feature expectations differ by {gap}"
        );
        mus.push(learned);
    }
    // features: pos0..pos4, shoulder, collision, tailgating
    assert!(
        mus[0][6] < mus[1][6],
        "seed {seed}: the good driver collides more"
    );
}

#[test]
fn highway_command_renders_both_drivers() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mmp"))
        .args(["highway", "--steps", "12"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("good driver") && text.contains("bad driver"));
    let frames: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with(':') || l.starts_with('A'))
        .collect();
    assert_eq!(frames.len(), 12);
    assert!(frames.iter().all(|l| l.contains('A') || l.contains('X')));
}

#[test]
fn bad_roads_are_refused_with_the_value() {
    use mmp::highway::HighwayError;
    assert_eq!(Highway::new(1, 0.1, 0).err(), Some(HighwayError::Period(1)));
    assert_eq!(
        Highway::new(20, 1.0, 0).err(),
        Some(HighwayError::Slip(1.0))
    );
    assert_eq!(
        Highway::new(20, -0.5, 0).err(),
        Some(HighwayError::Slip(-0.5))
    );
    assert!(
        matches!(Highway::new(20, f64::NAN, 0).err(), Some(HighwayError::Slip(s)) if s.is_nan())
    );
    let e = Highway::new(usize::MAX, 0.1, 0).unwrap_err().to_string();
    assert!(
        e.contains("period") && e.contains(&usize::MAX.to_string()),
        "{e}"
    );
    // through the command line: a non-zero exit naming the option and the value
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mmp"))
        .args(["highway", "--slip", "1.5"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--slip 1.5"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
