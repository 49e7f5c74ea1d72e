//! The Gauss-Newton solver of the batch MAP tracker (see [`super::BatchMap`]): the cost of
//! a trajectory, the forward Kalman pass and the Rauch-Tung-Striebel backward pass that
//! solve for the Gauss-Newton step, and the iteration with backtracking.

use super::*;

impl MapRun<'_> {
    /// The cost `J` of a trajectory (`+inf` if not finite or a target on a sensor).
    pub(super) fn cost(&self, traj: &[StateVector]) -> f64 {
        let d = traj[0] - self.m0;
        let w0 = self.p0chol.solve(&d);
        let mut j = 0.5 * d.dot(&w0);
        for (i, s) in self.samples.iter().enumerate() {
            let x = &traj[i + 1];
            if let Some(qc) = &s.qchol {
                let w = x - propagate(&traj[i], s.dt);
                j += 0.5 * w.dot(&qc.solve(&w));
            }
            match s.model.residual_value(s.z, x, self.min_r2) {
                Some(r) => {
                    let r = r / s.model.sd_rad();
                    j += 0.5 * r * r;
                }
                None => return f64::INFINITY,
            }
        }
        if j.is_finite() { j } else { f64::INFINITY }
    }

    /// Makes deterministic transitions exact: `x_j = F x_{j-1}` wherever `Q_j` is singular.
    pub(super) fn enforce_deterministic(&self, traj: &mut [StateVector]) {
        for (i, s) in self.samples.iter().enumerate() {
            if s.qchol.is_none() {
                traj[i + 1] = propagate(&traj[i], s.dt);
            }
        }
    }

    /// The forward Kalman pass linearised about `lin`: fills `xp, pp, xf, pf` (the last
    /// filtered covariance is the Laplace covariance of `x_k` when `lin` is the MAP), and,
    /// if `evidence`, the Laplace log-evidence (the Gauss-Newton steps do not need it).
    pub(super) fn forward(&mut self, lin: &[StateVector], evidence: bool) -> Result<()> {
        let k = self.samples.len();
        // Every entry is written below (index 0 here, i + 1 in step i).
        self.xp.resize(k + 1, StateVector::zeros());
        self.pp.resize(k + 1, StateMatrix::zeros());
        self.xf.resize(k + 1, StateVector::zeros());
        self.pf.resize(k + 1, StateMatrix::zeros());
        self.xp[0] = self.m0;
        self.pp[0] = self.p0;
        self.xf[0] = self.m0;
        self.pf[0] = self.p0;
        let mut log_evidence = 0.0;
        for (i, s) in self.samples.iter().enumerate() {
            let xm = propagate(&self.xf[i], s.dt);
            // F P F^T in the NCV closed form (exactly symmetric), plus Q_j.
            let pm = DETERMINISTIC.predict_covariance(&xm, &self.pf[i], s.dt) + s.q;
            let xl = &lin[i + 1];
            let (res, h) = s
                .model
                .residual(s.z, xl, 0.0)
                .ok_or_else(|| Error::NonFinite {
                    context: "batch MAP: target on the sensor".to_string(),
                })?;
            // Innovation of the pseudo-measurement y = res + H xl against H xm.
            let nu = res + h[0] * (xl[0] - xm[0]) + h[1] * (xl[1] - xm[1]);
            let ph = StateVector::new(
                pm[(0, 0)] * h[0] + pm[(0, 1)] * h[1],
                pm[(1, 0)] * h[0] + pm[(1, 1)] * h[1],
                pm[(2, 0)] * h[0] + pm[(2, 1)] * h[1],
                pm[(3, 0)] * h[0] + pm[(3, 1)] * h[1],
            );
            let r = s.model.sd_rad() * s.model.sd_rad();
            let sv = h[0] * ph[0] + h[1] * ph[1] + r;
            if !(sv > 0.0 && sv.is_finite()) {
                return Err(Error::NonFinite {
                    context: "batch MAP: innovation variance".to_string(),
                });
            }
            if evidence {
                log_evidence -= 0.5 * (nu * nu / sv + (std::f64::consts::TAU * sv).ln());
            }
            let kg = ph / sv;
            let xu = xm + kg * nu;
            // Joseph form with A = I - K H in its rank-one form (as in the EKF):
            // A P = P - K (P H^T)^T, then (A P) A^T = A P - ((A P) H^T) K^T, plus K R K^T,
            // symmetrised; written entry by entry (the same operations, in the same order,
            // as the matrix expressions `pm - kg ph^T`, `ap - aph kg^T + (kg kg^T) r` and
            // `(u + u^T) 0.5`).
            let ap = StateMatrix::from_fn(|i, j| pm[(i, j)] - kg[i] * ph[j]);
            let aph = StateVector::new(
                ap[(0, 0)] * h[0] + ap[(0, 1)] * h[1],
                ap[(1, 0)] * h[0] + ap[(1, 1)] * h[1],
                ap[(2, 0)] * h[0] + ap[(2, 1)] * h[1],
                ap[(3, 0)] * h[0] + ap[(3, 1)] * h[1],
            );
            let u =
                StateMatrix::from_fn(|i, j| (ap[(i, j)] - aph[i] * kg[j]) + (kg[i] * kg[j]) * r);
            let pu = StateMatrix::from_fn(|i, j| (u[(i, j)] + u[(j, i)]) * 0.5);
            self.xp[i + 1] = xm;
            self.pp[i + 1] = pm;
            self.xf[i + 1] = xu;
            self.pf[i + 1] = pu;
        }
        if evidence {
            self.log_evidence = log_evidence;
        }
        Ok(())
    }

    /// The Gauss-Newton step's end point from the linearisation point `lin`, into `out`:
    /// the forward pass and the RTS backward pass.
    pub(super) fn gauss_newton_step(
        &mut self,
        lin: &[StateVector],
        out: &mut Vec<StateVector>,
    ) -> Result<()> {
        self.forward(lin, false)?;
        let k = self.samples.len();
        out.clear();
        out.resize(k + 1, StateVector::zeros());
        out[k] = self.xf[k];
        for i in (0..k).rev() {
            let chol = cholesky(self.pp[i + 1], "batch MAP: smoother predicted covariance")?;
            // G^T = (P^-)^-1 F P_i
            let gt = chol.solve(&f_times(&self.pf[i], self.samples[i].dt));
            out[i] = self.xf[i] + gt.transpose() * (out[i + 1] - self.xp[i + 1]);
        }
        self.enforce_deterministic(out);
        if out.iter().all(|x| x.iter().all(|v| v.is_finite())) {
            Ok(())
        } else {
            Err(Error::NonFinite {
                context: "batch MAP: smoother step".to_string(),
            })
        }
    }

    /// Gauss-Newton with backtracking from the trajectory in `start` (replaced by the
    /// solution); returns its cost.
    pub(super) fn solve(&mut self, start: &mut Vec<StateVector>) -> Result<f64> {
        self.enforce_deterministic(start);
        let mut j = self.cost(start);
        if !j.is_finite() {
            return Ok(f64::INFINITY);
        }
        let mut step = std::mem::take(&mut self.trial);
        let mut trial = std::mem::take(&mut self.trial2);
        for _ in 0..self.config.max_iterations {
            if self.gauss_newton_step(start, &mut step).is_err() {
                break;
            }
            let mut alpha = 1.0;
            let mut accepted = None;
            for _ in 0..30 {
                trial.clear();
                trial.extend(start.iter().zip(&step).map(|(a, b)| a + (b - a) * alpha));
                self.enforce_deterministic(&mut trial);
                let jt = self.cost(&trial);
                if jt <= j {
                    accepted = Some(jt);
                    break;
                }
                alpha *= 0.5;
            }
            let Some(jt) = accepted else { break };
            std::mem::swap(start, &mut trial);
            let drop = j - jt;
            j = jt;
            if drop <= self.config.tolerance * (1.0 + j) {
                break;
            }
        }
        self.trial = step;
        self.trial2 = trial;
        Ok(j)
    }
}
