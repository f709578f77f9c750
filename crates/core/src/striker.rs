//! A striker driven through [`Effect`]: its contact particles move with it — a drop hammer
//! slowed by the lattice's reaction, or, with an infinite mass, an edge driven at a constant
//! speed. (Supports that hold one direction are a specimen's `Holds`.)

use crate::effects::Effect;
use crate::system::System;

/// Hold a striker's contact `particles` on `s`: prescribed (the striker moves them), their
/// mass and rotational inertia zero (counted with the striker's own).
pub fn hold_contact(s: &mut System, particles: &[usize]) {
    for &p in particles {
        s.prescribe(p);
        s.mass[p] = 0.0;
        s.inertia[p] = 0.0;
    }
}

/// The direction a [`Hammer`] moves in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Along x.
    X,
    /// Along y.
    Y,
}

/// The drop hammer: its contact particles move with it, and it slows by their reaction,
/// m_h·dv_h/dt = F_r. With an infinite mass it is a driven edge moving at a constant speed.
pub struct Hammer {
    /// The direction of motion.
    pub axis: Axis,
    /// Contact particles (prescribed, their mass counted with the hammer).
    pub particles: Vec<usize>,
    /// Hammer mass, kg.
    pub mass_kg: f64,
    /// Hammer velocity, m/s.
    pub v_m_s: f64,
    /// Hammer displacement along its axis, m.
    pub u_m: f64,
    /// Σ F_r·Δt, N·s.
    pub impulse_n_s: f64,
    /// The last reaction, N.
    pub reaction_n: f64,
    last_du: f64,
    work_j: f64,
}

impl Hammer {
    /// A hammer of `mass_kg` moving along y at `v0` (m/s) on `particles`.
    pub fn new(particles: Vec<usize>, mass_kg: f64, v0: f64) -> Self {
        Hammer { axis: Axis::Y, particles, mass_kg, v_m_s: v0, u_m: 0.0, impulse_n_s: 0.0, reaction_n: 0.0, last_du: 0.0, work_j: 0.0 }
    }

    /// A hammer of `mass_kg` (infinite: driven) moving along `axis` at `v0` (m/s) on `particles`.
    pub fn along(particles: Vec<usize>, axis: Axis, mass_kg: f64, v0: f64) -> Self {
        Hammer { axis, ..Hammer::new(particles, mass_kg, v0) }
    }

    /// `particles` driven along `axis` at a constant `v_m_s` (an infinite mass).
    pub fn driven(particles: Vec<usize>, axis: Axis, v_m_s: f64) -> Self {
        Hammer { axis, ..Hammer::new(particles, f64::INFINITY, v_m_s) }
    }
}

impl Effect for Hammer {
    fn name(&self) -> &'static str {
        "hammer"
    }
    fn before_integrate(&mut self, s: &mut System, _t: f64, dt: f64) {
        // The lattice pushes the contact particles with Σ f: that is the reaction on the hammer.
        let force = if self.axis == Axis::X { &s.fx } else { &s.fy };
        let f: f64 = self.particles.iter().map(|&p| force[p]).sum();
        // Work on the lattice over the last move, by the trapezoid the scheme conserves.
        self.work_j -= 0.5 * (self.reaction_n + f) * self.last_du;
        self.reaction_n = f;
        self.impulse_n_s += f * dt;
        self.v_m_s += f / self.mass_kg * dt;
        self.last_du = self.v_m_s * dt;
        self.u_m += self.last_du;
    }
    fn after_integrate(&mut self, s: &mut System, _t: f64, _dt: f64) {
        let (u, v) = if self.axis == Axis::X { (&mut s.ux, &mut s.vx) } else { (&mut s.uy, &mut s.vy) };
        for &p in &self.particles {
            u[p] = self.u_m;
            v[p] = self.v_m_s;
        }
    }
    fn external_work_j(&self) -> f64 {
        self.work_j
    }
}
