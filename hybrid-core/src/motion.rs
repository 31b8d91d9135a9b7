//! The motion that moves the state: a mode's own field, Filippov sliding on a surface or an
//! intersection of surfaces, or a contact on a guard, with its display.

use crate::model::{Direction, Model, Side, Watch};
use core::fmt::{self, Debug, Display};

/// Filippov sliding on `surface` between the region modes `alpha`, on `alpha_side` of the
/// surface, and `beta`, on the other, with the equivalent field
/// `v = r fα + (1 − r) fβ`, `r = fβn / (fβn − fαn)` ([`Motion::Filippov`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slide<M> {
    /// The surface slid along.
    pub surface: usize,
    /// Mode on the `alpha_side` of the surface.
    pub alpha: M,
    /// Mode on the other side.
    pub beta: M,
    /// The side of the surface that is `alpha`'s region.
    pub alpha_side: Side,
}

/// Filippov sliding on the intersection of two or three region surfaces with the
/// multilinear combination `v = Σ_c w_c(λ) f_c` of the `2^k` region modes around it that is
/// tangent to all of them (Dieci and Lopez; [`Motion::Intersection`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Intersection<M> {
    /// The surfaces, in increasing index (the first `count` are used).
    pub(crate) surfaces: [usize; MAX_SURFACES],
    /// How many surfaces (2 or 3).
    pub(crate) count: u8,
    /// The region modes around the intersection: `modes[Σⱼ cⱼ 2ʲ]` lies on the positive side
    /// of `surfaces[j]` where `cⱼ = 1` (the first `2^count` are used).
    pub(crate) modes: [M; CORNERS],
    /// Index into `modes` of the mode the motion was entered from, whose watch filters apply
    /// to the other surfaces.
    pub(crate) entered: u8,
    /// Which solution for the weights the motion follows: on two surfaces the root of the
    /// quadratic in `λ₀`, `false` for `(−b − √Δ)/2a`, `true` for `(−b + √Δ)/2a`, chosen where
    /// the motion begins and kept up to where it leaves the square (`false` on three surfaces;
    /// see the crate docs). A `bool`, not the `u8` the weights take: its niche holds
    /// [`Motion`]'s tag, which keeps a `Motion` as small as its largest kind.
    pub(crate) branch: bool,
}

impl<M: Copy> Intersection<M> {
    /// The surfaces slid along, in increasing index.
    pub fn surfaces(&self) -> &[usize] {
        &self.surfaces[..usize::from(self.count)]
    }

    /// The `2^k` region modes around the intersection of `k` surfaces, by corner: the mode at
    /// index `Σⱼ cⱼ 2ʲ` lies on the positive side of the `j`-th surface where `cⱼ = 1`.
    pub fn modes(&self) -> &[M] {
        &self.modes[..1 << self.count]
    }

    /// The mode the motion was entered from (its watch filters apply to the other surfaces).
    pub fn entered(&self) -> M {
        self.modes[usize::from(self.entered)]
    }

    /// Which solution for the weights the motion follows: on two surfaces the root of the
    /// quadratic in `λ₀`, 0 for `(−b − √Δ)/2a`, 1 for `(−b + √Δ)/2a`; 0 on three surfaces.
    pub fn branch(&self) -> u8 {
        u8::from(self.branch)
    }
}

/// The most switches the engine holds at once ([`Held`]).
pub const MAX_HELD: usize = 64 * HELD_WORDS;

/// Words of the bitset of held switches.
pub(crate) const HELD_WORDS: usize = 3;

/// Filippov sliding on the intersection of any number of switches ([`Model::switch_side`]):
/// the field `f₀ + Σᵢ uᵢ gᵢ` of a model affine in the switches' signs, with the *equivalent
/// control* `u` that keeps every held `hᵢ` at zero ([`Motion::Held`]). The held switches are
/// on their positive sides in `mode` (which means nothing); the others' sides are the ones the
/// motion keeps.
///
/// [`Model::switch_side`]: crate::Model::switch_side
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Held<M> {
    /// The mode whose sides of the other switches apply.
    pub(crate) mode: M,
    /// Bit `i % 64` of word `i / 64` set: switch `i` held.
    pub(crate) held: [u64; HELD_WORDS],
}

impl<M: Copy> Held<M> {
    /// Sliding on the switches `surfaces` (each `< MAX_HELD`) from `mode`.
    pub(crate) fn new(mode: M, surfaces: impl IntoIterator<Item = usize>) -> Self {
        let mut held = [0; HELD_WORDS];
        for i in surfaces {
            held[i / 64] |= 1 << (i % 64);
        }
        Held { mode, held }
    }

    /// The mode whose sides of the switches not held apply.
    pub fn mode(&self) -> M {
        self.mode
    }
}

impl<M> Held<M> {
    /// Whether switch `i` is held.
    pub fn holds(&self, i: usize) -> bool {
        i < MAX_HELD && self.held[i / 64] >> (i % 64) & 1 == 1
    }

    /// The held switches, in increasing index.
    pub fn surfaces(&self) -> impl Iterator<Item = usize> + '_ {
        self.held.iter().enumerate().flat_map(|(w, &bits)| {
            let mut rest = bits;
            core::iter::from_fn(move || {
                (rest != 0).then(|| {
                    let i = rest.trailing_zeros() as usize;
                    rest &= rest - 1;
                    64 * w + i
                })
            })
        })
    }

    /// The lowest-indexed held switch.
    fn first(&self) -> Option<usize> {
        let w = self.held.iter().position(|&w| w != 0)?;
        Some(64 * w + self.held[w].trailing_zeros() as usize)
    }

    /// How many switches are held.
    pub fn count(&self) -> usize {
        self.held.iter().map(|w| w.count_ones() as usize).sum()
    }
}

/// Contact after impacts on the guard `surface`: the field of `mode` presses into it and the
/// impacts accumulate, so the state stays on the guard and moves with `v = f_mode + μ d`
/// ([`Motion::Constrained`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Contact<M> {
    /// The guard slid along.
    pub surface: usize,
    /// The mode whose field presses into the guard.
    pub mode: M,
    /// The direction of the guard's crossings the impacts happen in.
    pub direction: Direction,
    /// Order of the contact: 1 when the field crosses the guard at a nonzero rate
    /// (`dh/dt ≠ 0`), 2 when it is tangent and its curvature presses in
    /// (`dh/dt = 0`, `d²h/dt² ≠ 0`: a position-level contact after an inelastic impact).
    pub order: u8,
}

/// What moves the state: one mode's field, or a sliding motion along a surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Motion<M> {
    /// The field of a mode.
    Mode(M),
    /// Filippov sliding on one region surface between the modes on its two sides.
    Filippov(Slide<M>),
    /// Filippov sliding on the intersection of two or three region surfaces (codimension 2
    /// or 3; see the crate docs).
    Intersection(Intersection<M>),
    /// Filippov sliding on the intersection of any number of switches, with the equivalent
    /// control of a field affine in their signs (see the crate docs).
    Held(Held<M>),
    /// Contact after impacts: the state stays on the guard and moves with `v = f_mode + μ d`,
    /// `d` the impact direction and `μ` the multiplier that keeps the contact (a follower
    /// riding its cam, a ball at rest on a floor; for every restitution).
    Constrained(Contact<M>),
}

impl<M: Copy> Motion<M> {
    /// The mode whose field the motion continues with when sliding ends in that mode's favour,
    /// or the mode itself: for Filippov sliding the mode `alpha`.
    pub fn base_mode(&self) -> M {
        match *self {
            Motion::Mode(m) => m,
            Motion::Filippov(s) => s.alpha,
            Motion::Intersection(i) => i.entered(),
            Motion::Held(h) => h.mode,
            Motion::Constrained(c) => c.mode,
        }
    }

    /// The surface a sliding motion slides along (`None` for a mode's field); on an
    /// intersection, the lower-indexed of its surfaces.
    pub fn sliding_surface(&self) -> Option<usize> {
        match *self {
            Motion::Mode(_) => None,
            Motion::Intersection(i) => Some(i.surfaces[0]),
            Motion::Held(h) => h.first(),
            Motion::Filippov(Slide { surface, .. })
            | Motion::Constrained(Contact { surface, .. }) => Some(surface),
        }
    }

    /// Whether the motion slides along surface `i`.
    #[inline]
    pub fn slides_on(&self, i: usize) -> bool {
        match self {
            Motion::Mode(_) => false,
            Motion::Filippov(s) => s.surface == i,
            Motion::Constrained(c) => c.surface == i,
            Motion::Intersection(x) => x.surfaces().contains(&i),
            Motion::Held(h) => h.holds(i),
        }
    }

    /// Which crossings of surface `i` are events in this motion: none of a surface it slides
    /// along, else those its base mode watches ([`Model::watch`]).
    #[inline]
    pub(crate) fn watch<Md, const N: usize, const S: usize>(&self, model: &Md, i: usize) -> Watch
    where
        Md: Model<N, S, Mode = M> + ?Sized,
    {
        if self.slides_on(i) {
            Watch::Ignore
        } else {
            model.watch(self.base_mode(), i)
        }
    }

    /// Whether the motion is a sliding motion.
    pub fn is_sliding(&self) -> bool {
        !matches!(self, Motion::Mode(_))
    }

    /// The number of surfaces the motion keeps the state on: 0 in a mode, 1 sliding on one
    /// surface (Filippov or constrained), `k` on an intersection of `k`.
    pub fn codimension(&self) -> usize {
        match *self {
            Motion::Mode(_) => 0,
            Motion::Filippov(_) | Motion::Constrained(_) => 1,
            Motion::Intersection(i) => usize::from(i.count),
            Motion::Held(h) => h.count(),
        }
    }

    /// The degrees of freedom of the motion in an `n`-dimensional state space,
    /// `max(n − codimension, 1)`: the dimension of the surface (or intersection) it moves on.
    /// Error control takes the RMS of the local error over these (see [`crate::Options`]).
    pub fn degrees_of_freedom(&self, n: usize) -> usize {
        n.saturating_sub(self.codimension()).max(1)
    }
}

impl<M: Debug> Display for Motion<M> {
    /// `A` in a mode, `sliding(A|B on 0)`, `sliding(A|B|C|D on 0&1)`, `sliding(A on 0&1&2&3)`
    /// (held switches), `constrained(A on 0)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Display::fmt(&self.named(|_| None), f)
    }
}

impl<M> Motion<M> {
    /// The motion for display with its surfaces named by `name` (by index where it gives
    /// `None`): `sliding(A|B on floor)`.
    pub fn named<F: Fn(usize) -> Option<&'static str>>(&self, name: F) -> NamedMotion<'_, M, F> {
        NamedMotion { motion: self, name }
    }
}

/// A [`Motion`] displayed with its surfaces named ([`Motion::named`]).
pub struct NamedMotion<'a, M, F> {
    motion: &'a Motion<M>,
    name: F,
}

impl<M: Debug, F: Fn(usize) -> Option<&'static str>> Debug for NamedMotion<'_, M, F> {
    /// As `Display`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Display::fmt(self, f)
    }
}

impl<M: Debug, F: Fn(usize) -> Option<&'static str>> Display for NamedMotion<'_, M, F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let surface = |f: &mut fmt::Formatter<'_>, i: usize| match (self.name)(i) {
            Some(name) => f.write_str(name),
            None => write!(f, "{i}"),
        };
        match self.motion {
            Motion::Mode(m) => write!(f, "{m:?}"),
            Motion::Filippov(Slide {
                surface: i,
                alpha,
                beta,
                ..
            }) => {
                write!(f, "sliding({alpha:?}|{beta:?} on ")?;
                surface(f, *i)?;
                f.write_str(")")
            }
            Motion::Intersection(x) => {
                f.write_str("sliding(")?;
                for (c, m) in x.modes[..1 << x.count].iter().enumerate() {
                    write!(f, "{}{m:?}", if c == 0 { "" } else { "|" })?;
                }
                f.write_str(" on ")?;
                for (j, &s) in x.surfaces[..usize::from(x.count)].iter().enumerate() {
                    if j > 0 {
                        f.write_str("&")?;
                    }
                    surface(f, s)?;
                }
                f.write_str(")")
            }
            Motion::Held(h) => {
                write!(f, "sliding({:?} on ", h.mode)?;
                for (j, s) in h.surfaces().enumerate() {
                    if j > 0 {
                        f.write_str("&")?;
                    }
                    surface(f, s)?;
                }
                f.write_str(")")
            }
            Motion::Constrained(Contact {
                surface: i, mode, ..
            }) => {
                write!(f, "constrained({mode:?} on ")?;
                surface(f, *i)?;
                f.write_str(")")
            }
        }
    }
}

/// The corner index `c` (bit `i` the side of the intersection's `i`-th surface, 1 positive)
/// with bit `side` inserted at position `j`: the corner of the intersection with one more
/// surface, at that position, on that side.
pub(crate) fn corner_with(c: usize, j: usize, side: bool) -> usize {
    (c & ((1 << j) - 1)) | (usize::from(side) << j) | ((c >> j) << (j + 1))
}

/// The corner index `c` with bit `j` taken out: the corner of the intersection without its
/// `j`-th surface.
pub(crate) fn corner_without(c: usize, j: usize) -> usize {
    (c & ((1 << j) - 1)) | ((c >> (j + 1)) << j)
}

/// The most region surfaces the engine slides on at once.
pub const MAX_SURFACES: usize = 3;

/// Corners around an intersection of [`MAX_SURFACES`] surfaces.
pub(crate) const CORNERS: usize = 1 << MAX_SURFACES;

/// The side (`±1`) of surface `j` on which corner `c` lies: `+1` where bit `j` of `c` is set.
pub(crate) fn corner_side(c: usize, j: usize) -> i8 {
    if c >> j & 1 == 1 {
        1
    } else {
        -1
    }
}

/// Values of the exit functions of a sliding motion (two per surface slid along; `+∞` where
/// unused).
pub(crate) type Exits = [f64; 2 * MAX_SURFACES];

#[cfg(test)]
mod tests {
    #[test]
    fn a_corner_with_one_more_surface_keeps_the_other_bits_in_order() {
        assert_eq!(super::corner_with(0b11, 1, false), 0b101);
        assert_eq!(super::corner_with(0b11, 0, false), 0b110);
        assert_eq!(super::corner_with(0b00, 2, true), 0b100);
        assert_eq!(super::corner_with(0b1, 0, true), 0b11);
        for c in 0..8 {
            for j in 0..3 {
                for side in [false, true] {
                    assert_eq!(super::corner_without(super::corner_with(c, j, side), j), c);
                }
            }
        }
    }
}
