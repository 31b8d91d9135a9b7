//! Ending a sliding motion and moving between sliding motions: the entry onto and the exit
//! from an intersection, and the motion that follows the end of a slide.

use super::Engine;
use crate::error::{Error, Fault, SurfaceRef};
use crate::event::EventKind;
use crate::geometry::probe_step;
use crate::model::Side;
use crate::model::{Direction, Model, Watch};
use crate::motion::{corner_side, corner_with, corner_without, Motion, CORNERS, MAX_SURFACES};
use crate::motion::{Contact, Intersection, Slide};
use crate::options::SlidingMethod;
use crate::sliding::filippov::{two_fold, TWO_FOLD};
use crate::sliding::intersection::{corner_point, interior, intersection_point, Leave, FOLD_EXIT};
use crate::sliding::motion_velocity;
use crate::stepper::Stepper;

/// How near its bound (0 or 1) a weight `λⱼ` of sliding on an intersection must be at the
/// located end of the sliding for the end to count as reaching that face of the square rather
/// than a fold of the weights (and how far apart two branches must be to count as distinct).
/// A heuristic: above the residue the location and the projection leave (of the order of the
/// tolerance); a fold within it of a face is taken as the face.
const FACE_BAND: f64 = 1e-3;

/// A set of region surfaces in index order, the modes at its corners (bit `i` of the corner
/// index set on the positive side of the `i`-th surface) and the corner a motion entered at.
type CornerSet<M> = ([usize; MAX_SURFACES], [M; CORNERS], usize);

impl<'a, Md, St, const N: usize, const S: usize> Engine<'a, Md, St, N, S>
where
    Md: Model<N, S>,
    St: Stepper<N>,
{
    /// Whether the slide `motion`, starting at the current point, moves into side `side` of
    /// surface `s`: by the sign of its mean rate over the probe step `δ` along it,
    /// `(h_s(t + δ) − h_s(t))/δ ≈ ψ + δ/2 · dψ/dt` (`ψ = dh_s/dt` along the slide, `dψ/dt` by a
    /// central difference over `±δ`); `true` where that is negligible (`≤ 10⁻⁶ (1 + ‖v‖∞)² δ`,
    /// the bound [`Self::contact`] puts on a curvature, times `δ`).
    ///
    /// Where an intersection's weight `λⱼ` reaches a face, the face's slide is tangent to
    /// surface `j` (`ψ = 0` is what `λⱼ = 0` means), and at the located exit `ψ` is the residue
    /// of the location and the projection, of either sign: there the trend decides. Where the
    /// weights end at a fold instead, `ψ` itself does.
    fn slide_moves_to(
        &mut self,
        motion: Motion<Md::Mode>,
        s: usize,
        side: i8,
    ) -> Result<bool, Fault> {
        let m = motion.base_mode();
        let (t, x) = (self.t, self.x);
        let v = motion_velocity(&mut self.probe, motion, t, &x)?;
        let psi0 = self.probe.rate(m, s, t, &x, &v)?;
        let delta = probe_step(&x, &v);
        let mut psi = [0.0; 2];
        for (p, dt) in psi.iter_mut().zip([delta, -delta]) {
            // The probe points are off the trajectory: where the model fails there, the
            // first-order sign decides.
            let (t, x) = (t + dt, x + v * dt);
            let probe = motion_velocity(&mut self.probe, motion, t, &x)
                .and_then(|w| self.probe.rate(m, s, t, &x, &w));
            match probe {
                Ok(r) => *p = r,
                Err(_) => return Ok(psi0 * f64::from(side) > 0.0),
            }
        }
        let mean = psi0 + 0.25 * (psi[0] - psi[1]);
        Ok(mean.abs() <= 1e-6 * (1.0 + v.amax()).powi(2) * delta || mean * f64::from(side) > 0.0)
    }

    /// [`Corner::leave`] for the corner of the two-surface intersection `motion` at the end
    /// of its probe step `δ` along it, `(t + δ, x + δ v)`, where at the current point the
    /// first-order signs leave no motion: at a tangential exit from the corner (several relays
    /// losing hold at one instant) the normal components of the fields that leave vanish
    /// there, and their trend decides. `None` where none leaves there either, or where the
    /// model fails at the probe point (off the trajectory).
    ///
    /// [`Corner::leave`]: crate::sliding::intersection::Corner::leave
    fn leave_ahead(
        &mut self,
        motion: Motion<Md::Mode>,
        except: Option<Leave>,
    ) -> Result<Option<Leave>, Fault> {
        let Motion::Intersection(Intersection {
            surfaces, modes, ..
        }) = motion
        else {
            return Ok(None);
        };
        let (t, x) = (self.t, self.x);
        let v = motion_velocity(&mut self.probe, motion, t, &x)?;
        let delta = probe_step(&x, &v);
        let (t, x) = (t + delta, x + v * delta);
        Ok(
            intersection_point(&mut self.probe, &surfaces, 2, &modes, t, &x)
                .ok()
                .and_then(|c| c.leave(except)),
        )
    }

    /// Ends the sliding motion because exit function `k` reached zero. The caller has
    /// projected the state onto the sliding surface.
    pub(super) fn end_sliding(&mut self, k: usize) -> Result<(), Fault> {
        let before = self.motion;
        let (surface, mode, side) = match before {
            Motion::Mode(_) => return Ok(()),
            Motion::Held(held) => return self.leave_switches(held),
            Motion::Intersection(Intersection {
                surfaces,
                count,
                modes,
                entered,
                branch,
            }) => {
                // λⱼ reached 0 (even k) or 1 (odd k): the state leaves surface j to that side
                // and slides on the others between the modes on that side. At a fold of two
                // surfaces' weights no face is reached: `j` then only feeds the face test,
                // which a fold fails.
                let count = usize::from(count);
                let fold = count == 2 && k == FOLD_EXIT;
                let (j, side) = if fold { (0, 0) } else { (k / 2, k % 2) };
                if count == 2 {
                    // The face of the square is Filippov sliding on the other surface between
                    // the two modes on that side of surface j. Where those do not both press
                    // into it (the weights reached the face of a repelling pair), or where the
                    // weights ceased to exist (a fold of the bilinear system), the motion
                    // leaves the corner as every field around it allows.
                    let (t, x) = (self.t, self.x);
                    let c = intersection_point(&mut self.probe, &surfaces, 2, &modes, t, &x)?;
                    let o = 1 - j;
                    let (below, above) = (side << j, side << j | 1 << o);
                    let tol = c.rounding();
                    let presses = c.n[o][below] > tol && c.n[o][above] < -tol;
                    // The weights reached the face when λⱼ is at its bound (to what the
                    // location and the projection leave of it); otherwise they ceased to exist
                    // at a fold, where both branches meet and no face is reached.
                    let bound = f64::from(side as u8);
                    let branch = u8::from(branch);
                    let (other, mine) = (1 - branch, c.weights(branch));
                    let at_face = !fold && mine.is_some_and(|l| (l[j] - bound).abs() <= FACE_BAND);
                    // The face's slide is tangent to surface j here; it leaves the corner only
                    // if it moves into side `side` of j after.
                    let face = Motion::Filippov(Slide {
                        surface: surfaces[o],
                        alpha: modes[below],
                        beta: modes[above],
                        alpha_side: Side::Negative,
                    });
                    let holds = at_face && presses;
                    if !holds || !self.slide_moves_to(face, surfaces[j], corner_side(below, j))? {
                        // At a face, where the other branch of weights lies inside the square
                        // and apart from this one (not at a fold where both meet), the sliding
                        // goes on with it: its velocity jumps within Filippov's set, logged as
                        // sliding on surface j starting again.
                        let goes_on = match (mine, c.weights(other)) {
                            (Some(a), Some(b)) => {
                                let apart = (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
                                at_face && interior(&b, 2) && apart > FACE_BAND
                            }
                            _ => false,
                        };
                        if goes_on {
                            self.motion = Motion::Intersection(Intersection {
                                surfaces,
                                count: 2,
                                modes,
                                entered,
                                branch: other == 1,
                            });
                            return self.log(surfaces[j], EventKind::SlidingStart, before);
                        }
                        // A face slide that returns to surface j is no way out.
                        let except = holds.then_some(Leave::Slide {
                            j: o,
                            positive: side == 1,
                        });
                        let leave = match c.leave(except) {
                            Some(leave) => Some(leave),
                            None => self.leave_ahead(before, except)?,
                        };
                        let Some(leave) = leave else {
                            // Between switches, the equivalent control decides.
                            if let Some(c) = self.switch_candidates(surfaces[j])? {
                                return self.decide_switches(&c, &[], surfaces[j]);
                            }
                            let reason = "no motion leaving the corner is consistent with the \
                                          fields around it";
                            return Err(Fault::from(
                                self.intersection_sliding(&surfaces[..2], reason),
                            ));
                        };
                        return self.leave_corner([surfaces[0], surfaces[1]], &modes, leave);
                    }
                }
                // The corners on that side of surface j, with bit j taken out of the index.
                let spread = |c: usize| corner_with(c, j, side == 1);
                let rest: Vec<usize> = (0..count)
                    .filter(|&i| i != j)
                    .map(|i| surfaces[i])
                    .collect();
                self.motion = if count == 2 {
                    Motion::Filippov(Slide {
                        surface: rest[0],
                        alpha: modes[spread(0)],
                        beta: modes[spread(1)],
                        alpha_side: Side::Negative,
                    })
                } else {
                    let mut next = [modes[0]; CORNERS];
                    for (c, m) in next.iter_mut().enumerate().take(1 << (count - 1)) {
                        *m = modes[spread(c)];
                    }
                    let mut kept = [0; MAX_SURFACES];
                    kept[..count - 1].copy_from_slice(&rest);
                    // The face's branch is the one that continues the cube's weights without
                    // λⱼ (where the cube has none, the one nearest to the square).
                    let (t, x, c) = (self.t, self.x, (count - 1) as u8);
                    let cube = intersection_point(&mut self.probe, &surfaces, 3, &modes, t, &x)?
                        .weights(0);
                    let face = intersection_point(&mut self.probe, &kept, c, &next, t, &x)?;
                    let branch = match cube {
                        Some(l) => {
                            let rest = [l[usize::from(j == 0)], l[if j == 2 { 1 } else { 2 }]];
                            let off = |b: u8| {
                                face.weights(b).map_or(f64::INFINITY, |f| {
                                    (f[0] - rest[0]).abs().max((f[1] - rest[1]).abs())
                                })
                            };
                            u8::from(off(1) < off(0))
                        }
                        None => face.nearest().map_or(0, |(_, b)| b),
                    };
                    Motion::Intersection(Intersection {
                        surfaces: kept,
                        count: c,
                        modes: next,
                        entered: corner_without(usize::from(entered), j) as u8,
                        branch: branch == 1,
                    })
                };
                self.sides[surfaces[j]] = if side == 1 { 1 } else { -1 };
                return self.log(surfaces[j], EventKind::SlidingEnd, before);
            }
            Motion::Filippov(Slide {
                surface,
                alpha,
                beta,
                alpha_side,
            }) => {
                // At a located exit both normal components are as accurate as the state: one
                // within a hundred relative tolerances of zero is that of a two-fold the
                // integration cannot tell from a pass next to it (near a two-fold the sliding
                // velocity is a ratio of two small numbers, and the point where the slide
                // meets a fold line moves far for a small error in the state).
                let rel = (100.0 * self.opt.rtol).max(TWO_FOLD);
                if two_fold(&mut self.probe, surface, alpha, beta, self.t, &self.x, rel)? {
                    return Err(Fault::from(Error::TwoFold {
                        surface: SurfaceRef::of(self.probe.model, surface),
                        at: self.here(),
                    }));
                }
                if k == 0 {
                    (surface, alpha, alpha_side)
                } else {
                    (surface, beta, alpha_side.opposite())
                }
            }
            Motion::Constrained(Contact {
                surface,
                mode,
                direction,
                ..
            }) => (surface, mode, Side::after(direction).opposite()),
        };
        self.motion = Motion::Mode(mode);
        self.sides[surface] = side.as_i8();
        self.log(surface, EventKind::SlidingEnd, before)
    }

    /// Sliding on a set of region surfaces (one, or the intersection of several), or in a mode
    /// at a corner where it is on another region surface too ([`Self::corner_surface`]), the
    /// state reaches region surface `j` in direction `d`. It is trapped on the intersection with
    /// `j` when the modes around it have a multilinear combination tangent to all the surfaces
    /// whose weights `λ` lie in the unit cube (within `1e-9`); it then slides on the
    /// intersection. Returns whether it does.
    pub(super) fn enter_intersection(&mut self, j: usize, d: Direction) -> Result<bool, Fault> {
        // The current set: its surfaces and the modes at its corners (bit i of the corner
        // index set on the positive side of surfaces[i]), and the corner of the base mode.
        let mut surfaces = [0; MAX_SURFACES];
        let mut near = [self.motion.base_mode(); CORNERS];
        let (k, entered) = match self.motion {
            Motion::Filippov(Slide {
                surface,
                alpha,
                beta,
                alpha_side,
            }) => {
                surfaces[0] = surface;
                let a = usize::from(alpha_side == Side::Positive);
                near[a] = alpha;
                near[1 - a] = beta;
                (1, a)
            }
            Motion::Intersection(Intersection {
                surfaces: s,
                count,
                modes,
                entered,
                ..
            }) => {
                surfaces = s;
                near = modes;
                (usize::from(count), usize::from(entered))
            }
            Motion::Mode(m) => {
                // At a corner: on another region surface (within `surface_tol`) at the crossing
                // of `j`, with the mode across it.
                let Some((s, across)) = self.corner_surface(m, j)? else {
                    return Ok(false);
                };
                surfaces[0] = s;
                let a = usize::from(self.sides[s] > 0);
                near[a] = m;
                near[1 - a] = across;
                (1, a)
            }
            _ => return Ok(false),
        };
        if k >= MAX_SURFACES || surfaces[..k].contains(&j) {
            return Ok(false);
        }
        let (t, x) = (self.t, self.x);
        let Some((joined, modes, entered)) =
            self.joined_with(&surfaces, &near, k, entered, j, d)?
        else {
            return Ok(false);
        };
        let point = corner_point(&mut self.probe, &joined[..=k], &modes[..2 << k], t, &x)?;
        if let Some(branch) = point.inside() {
            let on = Intersection {
                surfaces: joined,
                count: (k + 1) as u8,
                modes,
                entered: entered as u8,
                branch: branch == 1,
            };
            return self.slide_on(on, j, d);
        }
        // The state may have reached a third surface at the same instant (within
        // `surface_tol`: a spiral into a triple corner ends so): the intersection of all three
        // may hold it where the two do not.
        if k + 1 < MAX_SURFACES {
            if let Some((m, dm)) = self.also_on(modes[entered], &joined[..=k], j)? {
                if let Some((triple, corners, at)) =
                    self.joined_with(&joined, &modes, k + 1, entered, m, dm)?
                {
                    let point = corner_point(&mut self.probe, &triple, &corners, t, &x)?;
                    if let Some(branch) = point.inside() {
                        self.sides[m] = dm.sign() as i8;
                        let on = Intersection {
                            surfaces: triple,
                            count: (k + 2) as u8,
                            modes: corners,
                            entered: at as u8,
                            branch: branch == 1,
                        };
                        return self.slide_on(on, j, d);
                    }
                }
            }
        }
        // No sliding on the intersection holds the state: on a corner of two surfaces it
        // leaves in the motion consistent with every field around it (the corner's
        // decision is for two surfaces only).
        if k == 1 {
            if let Some(leave) = point.leave(None) {
                self.leave_corner([joined[0], joined[1]], &modes, leave)?;
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// The set of `k` surfaces `surfaces` with the modes `near` at its corners (the motion
    /// entered at corner `entered`) joined by surface `j`, reached moving in `d`: the surfaces
    /// in index order, the modes at the `2^(k+1)` corners (those across `j` asked at points just
    /// off the surfaces on each mode's own side, back along its field: on a surface itself a
    /// model that finds regions by the signs of the other surfaces could answer for either
    /// side) and the corner entered; `None` where a crossing of `j` is no switch.
    fn joined_with(
        &mut self,
        surfaces: &[usize; MAX_SURFACES],
        near: &[Md::Mode; CORNERS],
        k: usize,
        entered: usize,
        j: usize,
        d: Direction,
    ) -> Result<Option<CornerSet<Md::Mode>>, Fault> {
        let mut far = *near;
        for c in 0..1 << k {
            far[c] = match self.mode_across(near[c], j, d)? {
                Some(next) => next,
                None => return Ok(None),
            };
        }
        // `j` takes bit `pos` of the corner index.
        let pos = surfaces[..k].iter().filter(|&&s| s < j).count();
        let mut joined = [0; MAX_SURFACES];
        joined[..pos].copy_from_slice(&surfaces[..pos]);
        joined[pos] = j;
        joined[pos + 1..=k].copy_from_slice(&surfaces[pos..k]);
        // The state was on the side of `j` opposite to `d` before the crossing.
        let near_positive = d == Direction::Falling;
        let mut modes = [near[0]; CORNERS];
        for c in 0..1 << k {
            modes[corner_with(c, pos, near_positive)] = near[c];
            modes[corner_with(c, pos, !near_positive)] = far[c];
        }
        Ok(Some((
            joined,
            modes,
            corner_with(entered, pos, near_positive),
        )))
    }

    /// A region surface other than `set` that the state is on too (within `surface_tol`),
    /// watched both ways by `m`, with the direction that crosses it from its recorded side.
    fn also_on(
        &mut self,
        m: Md::Mode,
        set: &[usize],
        j: usize,
    ) -> Result<Option<(usize, Direction)>, Fault> {
        for s in (0..S).filter(|s| !set.contains(s) && *s != j) {
            if self.probe.model.watch(m, s) == Watch::Either
                && self.surface_here(s)?.abs() <= self.opt.surface_tol
            {
                let d = if self.sides[s] > 0 {
                    Direction::Falling
                } else {
                    Direction::Rising
                };
                return Ok(Some((s, d)));
            }
        }
        Ok(None)
    }

    /// Sliding on the intersection `on` begins, reached by crossing `j` in `d`.
    fn slide_on(
        &mut self,
        on: Intersection<Md::Mode>,
        j: usize,
        d: Direction,
    ) -> Result<bool, Fault> {
        let before = self.motion;
        self.motion = Motion::Intersection(on);
        self.sides[j] = d.sign() as i8;
        let _ = self.project(None)?;
        self.log(j, EventKind::SlidingStart, before)?;
        Ok(true)
    }

    /// Leaves the corner of `surfaces` (in index order; `modes[c]` at corner `c`, bit `j` of
    /// `c` set on the positive side of `surfaces[j]`) in the motion `leave`, setting the sides
    /// of both surfaces to the ones it moves into. Logs one event per surface the motion
    /// changed on, at the same instant: slides that ended, then crossings, then slides that
    /// began (each in surface order); the first names the motion before, every one the motion
    /// after.
    fn leave_corner(
        &mut self,
        surfaces: [usize; 2],
        modes: &[Md::Mode; CORNERS],
        leave: Leave,
    ) -> Result<(), Fault> {
        let before = self.motion;
        let old = surfaces.map(|s| (s, self.sides[s]));
        match leave {
            Leave::Mode(c) => {
                self.motion = Motion::Mode(modes[c]);
                self.sides[surfaces[0]] = corner_side(c, 0);
                self.sides[surfaces[1]] = corner_side(c, 1);
            }
            Leave::Slide { j, positive } => {
                let o = 1 - j;
                let minus = usize::from(positive) << o;
                self.motion = Motion::Filippov(Slide {
                    surface: surfaces[j],
                    alpha: modes[minus],
                    beta: modes[minus | 1 << j],
                    alpha_side: Side::Negative,
                });
                self.sides[surfaces[j]] = -1;
                self.sides[surfaces[o]] = corner_side(minus, o);
            }
        }
        let _ = self.project(None)?;
        self.log_changes(before, &old, true)
    }

    /// The region surface other than `j` that the state, in mode `m`, is on (`|h| ≤
    /// surface_tol`), with the mode across it, if any: a corner that a crossing of `j` reaches.
    fn corner_surface(
        &mut self,
        m: Md::Mode,
        j: usize,
    ) -> Result<Option<(usize, Md::Mode)>, Fault> {
        if self.opt.sliding != SlidingMethod::Filippov {
            return Ok(None);
        }
        for s in (0..S).filter(|&s| s != j) {
            if self.probe.model.watch(m, s) != Watch::Either
                || self.surface_here(s)?.abs() > self.opt.surface_tol
            {
                continue;
            }
            let d = if self.sides[s] > 0 {
                Direction::Falling
            } else {
                Direction::Rising
            };
            if let Some(across) = self.mode_across(m, s, d)? {
                return Ok(Some((s, across)));
            }
        }
        Ok(None)
    }
}
