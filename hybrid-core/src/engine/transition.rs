//! What a located crossing does to the motion: a region switch (crossing, Filippov sliding,
//! repelling), a jump, the start or end of a slide on several surfaces.

use super::Engine;
use crate::error::Fault;
use crate::event::EventKind;
use crate::model::Side;
use crate::model::{Direction, Model, Transition};
use crate::motion::{Intersection, Slide};
use crate::motion::{Motion, MAX_SURFACES};
use crate::options::SlidingMethod;
use crate::stepper::Stepper;

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// Applies, in index order, the crossings a step without located events leaves for its
    /// end: every watched surface whose sign at the current point is opposite to the side
    /// recorded for it (the surfaces slid along are not watched). Returns whether it applied
    /// any.
    pub(super) fn cross_unlocated(&mut self) -> Result<bool, Fault> {
        let mut any = false;
        for i in 0..S {
            let side = f64::from(self.sides[i]);
            let d = if side > 0.0 {
                Direction::Falling
            } else {
                Direction::Rising
            };
            if side != 0.0 && self.watch(i).admits(d) && self.surface_here(i)? * side < 0.0 {
                self.cross(i, d)?;
                any = true;
            }
        }
        Ok(any)
    }

    /// A crossing of surface `i` in direction `d` at the current point.
    pub(super) fn cross(&mut self, i: usize, d: Direction) -> Result<(), Fault> {
        let (entry, m) = (self.motion, self.motion.base_mode());
        let transition = self.probe.model.transition(m, i, d, self.t, &self.x);
        if let Transition::None = transition {
            self.sides[i] = d.sign() as i8;
            return Ok(());
        }
        if let Transition::Switch(next) = transition {
            // Switches are decided by the equivalent control: two or more where the mode's
            // field is affine in the signs of all its switches, more than the multilinear
            // construction's three, or any while sliding on held switches. Two or three of a
            // field not affine in its signs take the multilinear construction below.
            let switches = if self.opt.sliding == SlidingMethod::Filippov {
                self.switch_candidates(i)?
            } else {
                None
            };
            if let Some(c) = &switches {
                if c.len() > MAX_SURFACES
                    || matches!(entry, Motion::Held(_))
                    || (c.len() > 1 && self.affine_in_signs()?)
                {
                    return self.decide_switches(c, &[], i);
                }
            }
            if let Motion::Held(held) = entry {
                // A region surface between declared modes reached while sliding on switches:
                // the held motion crosses it where it goes on beyond it; where the switches do
                // not all hold beyond it, every held switch is let go below and `settle`
                // decides after the crossing.
                if self.held_crosses(held, next, i, d)? {
                    return Ok(());
                }
            }
            match entry {
                Motion::Filippov(Slide { alpha, .. })
                    if self.opt.sliding == SlidingMethod::Filippov
                        && next != alpha
                        && self.enter_intersection(i, d)? =>
                {
                    return Ok(());
                }
                Motion::Intersection(Intersection { count, .. })
                    if usize::from(count) < MAX_SURFACES && self.enter_intersection(i, d)? =>
                {
                    return Ok(());
                }
                Motion::Mode(_) if next != m && self.enter_intersection(i, d)? => {
                    return Ok(());
                }
                Motion::Filippov(Slide { surface, alpha, .. })
                    if matches!(self.opt.sliding, SlidingMethod::SeedBisection { .. })
                        && surface != i
                        && next != alpha
                        && self.pushes_back(next, i, d)? =>
                {
                    // Sliding on one surface, the state reaches a second one that holds it
                    // too: the algorithm cannot slide on both, and alternating between them
                    // drifts off the intersection.
                    let mut both = [surface, i];
                    both.sort_unstable();
                    let reason = "the seed's algorithm slides on one surface at a time, and a \
                                  second region surface is reached whose modes push back into it";
                    return Err(Fault::from(self.intersection_sliding(&both, reason)));
                }
                Motion::Intersection(Intersection {
                    surfaces, count, ..
                }) => {
                    if let Some(c) = &switches {
                        return self.decide_switches(c, &[], i);
                    }
                    let reason = if usize::from(count) < MAX_SURFACES {
                        "a further region surface is reached and the modes beyond it do not \
                         slide back to it"
                    } else {
                        "a fourth region surface is reached"
                    };
                    return Err(Fault::from(
                        self.intersection_sliding(&surfaces[..usize::from(count)], reason),
                    ));
                }
                _ => {}
            }
        }
        if self.motion.is_sliding() {
            if let Transition::Jump { mode, state } = transition {
                if mode == m && self.is_fixed_point(&state) {
                    // A jump that changes nothing while sliding: not an event.
                    self.sides[i] = d.sign() as i8;
                    return Ok(());
                }
                if mode == m && self.jump_keeps_sliding(i, &state)? {
                    let before = self.motion;
                    self.sides[i] = 0;
                    self.x = state;
                    let _ = self.project(None)?;
                    self.log(i, EventKind::Jump, before)?;
                    return self.check_zeno(i, d, mode);
                }
            }
            let before = self.motion;
            let surface = self.sliding_surface().unwrap_or(i);
            if let Motion::Filippov(Slide { alpha_side, .. }) = before {
                // Back in α, on α's side of the surface it slid along (on it, in fact):
                // `settle` decides with the next field whether it crosses or slides again.
                self.sides[surface] = alpha_side.as_i8();
            }
            if let Motion::Intersection(x) = before {
                // Likewise in the mode entered, on its own side of each surface slid along.
                for &s in x.surfaces() {
                    if let Some(side) = self.side_of_mode(m, s) {
                        self.sides[s] = side;
                    }
                }
            }
            self.motion = Motion::Mode(m);
            if let Motion::Held(held) = before {
                // Every held switch is let go (on its surface: `settle` decides after the
                // jump or the crossing which hold again), one event each, counted as one. Its
                // side is the one the mode after carries (the sign its field reads): a side
                // kept from before the hold would hide the crossing that field makes.
                let beyond = match transition {
                    Transition::Switch(beta) => beta,
                    _ => m,
                };
                let mut prior = before;
                for (n, s) in held.surfaces().enumerate() {
                    if let Some(side) = self.probe.model.switch_side(beyond, s) {
                        self.sides[s] = side.as_i8();
                    }
                    self.log_counted(s, EventKind::SlidingEnd, prior, n == 0)?;
                    prior = self.motion;
                }
            } else {
                self.log(surface, EventKind::SlidingEnd, before)?;
            }
        }
        match transition {
            Transition::None => Ok(()),
            Transition::Switch(beta) => {
                self.region(i, d, m, beta)?;
                if let (Motion::Held(held), Motion::Filippov(_)) = (entry, self.motion) {
                    // Switches let go at a region surface that holds the state: it would slide
                    // on the surface and decide the switches on it at once, which the engine
                    // does not represent (the slide takes the switches' sides as they were).
                    let reason = "switches let go at a region surface between declared modes \
                                  that holds the state on it";
                    return Err(self.on_held_and_region(held, i, reason));
                }
                Ok(())
            }
            Transition::Jump { mode, state } => self.jump(i, d, m, mode, state),
        }
    }

    /// Region switch from `alpha` to `beta` across surface `i`, reached moving in `d`:
    /// crossing if `beta`'s field carries on in `d`, Filippov sliding if it pushes back.
    fn region(
        &mut self,
        i: usize,
        d: Direction,
        alpha: Md::Mode,
        beta: Md::Mode,
    ) -> Result<(), Fault> {
        let before = self.motion;
        self.sides[i] = d.sign() as i8;
        if alpha == beta {
            return Ok(());
        }
        if self.opt.sliding != SlidingMethod::Off {
            let beta_pushes_back = self.pushes_back(beta, i, d)?;
            // `alpha` reached the surface moving in `d`: `settle` found it so (`contact`, in
            // regions.rs), or
            // the step saw it cross. Where its normal component points back (a rounding of a
            // grazing: it crosses within the event tolerance, as the step saw), `beta` pushing
            // back still makes it a slide, which ends at once if `alpha` does turn back.
            if beta_pushes_back {
                self.motion = Motion::Filippov(Slide {
                    surface: i,
                    alpha,
                    beta,
                    alpha_side: Side::after(d).opposite(),
                });
                let _ = self.project(None)?;
                return self.log(i, EventKind::SlidingStart, before);
            }
        }
        self.motion = Motion::Mode(beta);
        self.log(i, EventKind::Crossing, before)
    }

    /// Whether the field of `beta`, across region surface `i` reached moving in `d`, pushes
    /// back into the surface at the current point (against `d`).
    fn pushes_back(&mut self, beta: Md::Mode, i: usize, d: Direction) -> Result<bool, Fault> {
        Ok(self
            .contact(beta, i)?
            .is_some_and(|(dir, _)| dir.sign() * d.sign() < 0.0))
    }

    /// On region surface `i`, mode `m` moves into its own region (direction `d`, no
    /// transition that way) while the mode across the surface moves away into its region too:
    /// a repelling surface. Logs it and takes the mode on the positive side (`h > 0`).
    pub(super) fn repels(&mut self, i: usize, d: Direction, m: Md::Mode) -> Result<bool, Fault> {
        if !matches!(
            self.probe.model.transition(m, i, d, self.t, &self.x),
            Transition::None
        ) {
            return Ok(false);
        }
        let beta = match self
            .probe
            .model
            .transition(m, i, d.reverse(), self.t, &self.x)
        {
            Transition::Switch(beta) if beta != m => beta,
            _ => return Ok(false),
        };
        if self.contact(beta, i)?.map(|(dir, _)| dir) != Some(d.reverse()) {
            return Ok(false);
        }
        let before = self.motion;
        let positive = if d == Direction::Rising { m } else { beta };
        self.motion = Motion::Mode(positive);
        self.sides[i] = 1;
        self.log(i, EventKind::Repelling, before)?;
        Ok(true)
    }
}
