//! Figure 5.11: MEC trajectories over the weighting lambda and the contact
//! estimate's sigma (0.2 m/s towards a surface at 0.15 m).

use force_reflection::impact::{MecProblem, MecTrajectory, mec_trajectory};

/// One family of trajectories.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MecFamily {
    /// (lambda, sigma) of each trajectory.
    pub parameters: Vec<(f64, f64)>,
    pub trajectories: Vec<MecTrajectory>,
}

/// Figure 5.11 (a, b): lambda = 10, 100, 1000, 10000 at sigma = 10 mm, and
/// the unimpeded path (lambda = 0) first.
pub fn over_lambda() -> Result<MecFamily, String> {
    family(
        [0.0, 1e1, 1e2, 1e3, 1e4]
            .iter()
            .map(|&l| (l, 0.01))
            .collect(),
    )
}

/// Figure 5.11 (c, d): sigma = 5, 10, 15, 20 mm at lambda = 1000.
pub fn over_sigma() -> Result<MecFamily, String> {
    family(
        [0.005, 0.01, 0.015, 0.02]
            .iter()
            .map(|&s| (1e3, s))
            .collect(),
    )
}

fn family(parameters: Vec<(f64, f64)>) -> Result<MecFamily, String> {
    let trajectories = parameters
        .iter()
        .map(|&(l, s)| {
            mec_trajectory(&MecProblem::figure_5_11(l, s), 1e-3, 10.0).map_err(|e| e.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(MecFamily {
        parameters,
        trajectories,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figure_5_11_orderings() {
        let l = over_lambda().unwrap();
        let speeds: Vec<f64> = l
            .trajectories
            .iter()
            .map(|t| t.impact_speed.unwrap())
            .collect();
        assert!(
            (speeds[0] - 0.2).abs() < 1e-9,
            "unimpeded path hits at the command speed"
        );
        for w in speeds.windows(2) {
            assert!(w[1] < w[0], "larger lambda, slower impact: {speeds:?}");
        }
        let s = over_sigma().unwrap();
        let arrivals: Vec<f64> = s
            .trajectories
            .iter()
            .map(|t| t.impact_time.unwrap())
            .collect();
        for w in arrivals.windows(2) {
            assert!(w[1] > w[0], "larger sigma, more conservative: {arrivals:?}");
        }
    }
}
