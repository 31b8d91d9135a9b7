#[derive(Clone, Debug, PartialEq)]
struct Relay {
    pub a: f64,
}
impl ::core::default::Default for Relay {
    fn default() -> Self {
        Relay { a: 0.5 }
    }
}
///Modes of [`Relay`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum RelayMode {
    On,
}
impl ::core::fmt::Display for RelayMode {
    fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
        f.write_str(
            match self {
                RelayMode::On => "On",
            },
        )
    }
}
impl Relay {
    ///Index of state `x` in the state vector.
    pub const X: usize = 0usize;
    ///Index of surface `s`.
    pub const S: usize = 0usize;
    /// State names, in state-vector order.
    pub const STATE_NAMES: [&'static str; 1usize] = ["x"];
    /// Surface names, in index order.
    pub const SURFACE_NAMES: [&'static str; 1usize] = ["s"];
    /// Every mode, in declaration order.
    pub const MODES: [RelayMode; 1usize] = [RelayMode::On];
    /// The state vector from its components, by name.
    #[allow(clippy::too_many_arguments)]
    pub fn state(x: f64) -> ::hybrid::State<1usize> {
        ::hybrid::State::<1usize>::from([x])
    }
    ///Returns the model with `a` set to `value`.
    #[must_use]
    pub fn with_a(mut self, value: f64) -> Self {
        self.a = value;
        self
    }
}
///A mode of [`Relay`] with the side of each of its switches (the surfaces its modes read by `sign(..)`, [`Relay::SWITCHES`]): the model's `Model::Mode`. A crossing of a switch flips its side; `Debug` shows the sides by surface name, `Mode[s+ r-]`.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct RelaySwitched {
    /// The declared mode.
    pub mode: RelayMode,
    /// Bit `i % 64` of word `i / 64` set: surface `i` on its positive side (switches
    /// only; the other bits are zero).
    sides: [u64; 1usize],
}
impl RelaySwitched {
    /// The side of surface `surface`, or `None` when it is not a switch.
    pub fn side(&self, surface: usize) -> ::core::option::Option<::hybrid::Side> {
        if !Relay::SWITCHES.contains(&surface) {
            return ::core::option::Option::None;
        }
        ::core::option::Option::Some(
            if (self.sides[surface / 64] >> (surface % 64)) & 1 == 1 {
                ::hybrid::Side::Positive
            } else {
                ::hybrid::Side::Negative
            },
        )
    }
    /// The mode with switch `surface` on `side` (the mode itself when `surface` is not
    /// a switch).
    #[must_use]
    pub fn with_side(mut self, surface: usize, side: ::hybrid::Side) -> Self {
        if Relay::SWITCHES.contains(&surface) {
            let bit = 1u64 << (surface % 64);
            match side {
                ::hybrid::Side::Positive => self.sides[surface / 64] |= bit,
                ::hybrid::Side::Negative => self.sides[surface / 64] &= !bit,
            }
        }
        self
    }
    /// `sign(surface)` in this mode: `±1.0` by its side.
    #[doc(hidden)]
    #[inline]
    pub fn __hybrid_sign(&self, surface: usize) -> f64 {
        if (self.sides[surface / 64] >> (surface % 64)) & 1 == 1 { 1.0 } else { -1.0 }
    }
}
impl ::core::fmt::Debug for RelaySwitched {
    /// `Mode[s+ r-]`: the declared mode and the side of each switch.
    fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
        ::core::write!(f, "{:?}[", self.mode)?;
        for (k, &s) in Relay::SWITCHES.iter().enumerate() {
            let sign = if self.__hybrid_sign(s) > 0.0 { '+' } else { '-' };
            let gap = if k == 0 { "" } else { " " };
            ::core::write!(f, "{gap}{}{sign}", Relay::SURFACE_NAMES[s])?;
        }
        f.write_str("]")
    }
}
impl ::core::fmt::Display for RelaySwitched {
    /// As `Debug`: `Mode[s+ r-]`.
    fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
        ::core::fmt::Debug::fmt(self, f)
    }
}
impl Relay {
    /// The switches: the surfaces the modes read by `sign(..)`, by index.
    pub const SWITCHES: [usize; 1usize] = [0usize];
    /// `mode` with each switch on the side of its surface's sign at `(t, x)` (a surface
    /// at exactly zero counts as positive; where the state starts on a switch the
    /// engine decides at once whether it crosses or slides): the mode to start a run
    /// in.
    pub fn start(
        &self,
        mode: RelayMode,
        t: f64,
        x: &::hybrid::State<1usize>,
    ) -> RelaySwitched {
        let mut m = RelaySwitched {
            mode,
            sides: [0; 1usize],
        };
        for &s in &Relay::SWITCHES {
            let h = <Self as ::hybrid::Model<1usize, 1usize>>::surface(self, s, t, x);
            if h >= 0.0 {
                m.sides[s / 64] |= 1u64 << (s % 64);
            }
        }
        m
    }
    /// `mode` entered by a jump from `before` to the state `x`: each switch on the side
    /// of its surface's sign there, or on its side before where the surface is zero.
    #[doc(hidden)]
    pub fn __hybrid_after_jump(
        &self,
        mode: RelayMode,
        before: RelaySwitched,
        t: f64,
        x: &::hybrid::State<1usize>,
    ) -> RelaySwitched {
        let mut m = RelaySwitched { mode, ..before };
        for &s in &Relay::SWITCHES {
            let h = <Self as ::hybrid::Model<1usize, 1usize>>::surface(self, s, t, x);
            if h > 0.0 {
                m.sides[s / 64] |= 1u64 << (s % 64);
            } else if h < 0.0 {
                m.sides[s / 64] &= !(1u64 << (s % 64));
            }
        }
        m
    }
}
#[automatically_derived]
impl ::hybrid::Model<1usize, 1usize> for Relay {
    type Mode = RelaySwitched;
    #[inline]
    #[allow(unused_variables, clippy::let_and_return)]
    fn field(
        &self,
        __mode: RelaySwitched,
        t: f64,
        __x: &::hybrid::State<1usize>,
    ) -> ::hybrid::State<1usize> {
        let a: f64 = self.a;
        let x: f64 = __x[0usize];
        let __hybrid_switched: RelaySwitched = __mode;
        let __mode: RelayMode = __hybrid_switched.mode;
        let __hybrid_t: f64 = t;
        let __hybrid_sign_s: f64 = __hybrid_switched.__hybrid_sign(0usize);
        match __mode {
            RelayMode::On => {
                let __hybrid_d0: f64 = -__hybrid_sign_s + a;
                ::hybrid::State::<1usize>::from([__hybrid_d0])
            }
        }
    }
    #[inline]
    #[allow(unused_variables, clippy::let_and_return)]
    fn surface(&self, __surface: usize, t: f64, __x: &::hybrid::State<1usize>) -> f64 {
        let a: f64 = self.a;
        let x: f64 = __x[0usize];
        match __surface {
            0usize => {
                let __hybrid_h: f64 = x;
                __hybrid_h
            }
            _ => f64::NAN,
        }
    }
    #[inline]
    fn switch_side(
        &self,
        __mode: RelaySwitched,
        __surface: usize,
    ) -> ::core::option::Option<::hybrid::Side> {
        __mode.side(__surface)
    }
    #[inline]
    #[allow(unused_variables, clippy::let_and_return)]
    fn field_with_signs(
        &self,
        __mode: RelaySwitched,
        t: f64,
        __x: &::hybrid::State<1usize>,
        __signs: &[f64; 1usize],
    ) -> ::core::option::Option<::hybrid::State<1usize>> {
        let a: f64 = self.a;
        let x: f64 = __x[0usize];
        let __hybrid_switched: RelaySwitched = __mode;
        let __mode: RelayMode = __hybrid_switched.mode;
        let __hybrid_t: f64 = t;
        let __hybrid_sign_s: f64 = __signs[0usize];
        ::core::option::Option::Some(
            match __mode {
                RelayMode::On => {
                    let __hybrid_d0: f64 = -__hybrid_sign_s + a;
                    ::hybrid::State::<1usize>::from([__hybrid_d0])
                }
            },
        )
    }
    /// Exact rates `dh/dt = ∂h/∂t + ∇h·f`, differentiated by the macro; the central
    /// difference for surfaces it cannot differentiate.
    #[inline]
    #[allow(unused_variables, unused_parens, clippy::all)]
    fn surface_rate(
        &self,
        __surface: usize,
        t: f64,
        __x: &::hybrid::State<1usize>,
        __f: &::hybrid::State<1usize>,
    ) -> f64 {
        let a: f64 = self.a;
        let x: f64 = __x[0usize];
        match __surface {
            0usize => __f[0usize],
            _ => f64::NAN,
        }
    }
    /// `Σᵢ dσᵢ ∂f/∂σᵢ`, the field's derivative in the signs of the switches,
    /// differentiated by the macro (`None`, the field again, for modes beyond it).
    #[allow(unused_variables, unused_parens, unreachable_patterns, clippy::all)]
    fn field_sign_derivative(
        &self,
        __mode: RelaySwitched,
        t: f64,
        __x: &::hybrid::State<1usize>,
        __signs: &[f64; 1usize],
        __dsigns: &[f64; 1usize],
    ) -> ::core::option::Option<::hybrid::State<1usize>> {
        let a: f64 = self.a;
        let x: f64 = __x[0usize];
        let __hybrid_switched: RelaySwitched = __mode;
        let __mode: RelayMode = __hybrid_switched.mode;
        let __hybrid_t: f64 = t;
        let __hybrid_sign_s: f64 = __signs[0usize];
        let __hybrid_dsign_s: f64 = __dsigns[0usize];
        match __mode {
            RelayMode::On => {
                let __hybrid_g0: f64 = (-(__hybrid_dsign_s));
                ::core::option::Option::Some(
                    ::hybrid::State::<1usize>::from([__hybrid_g0]),
                )
            }
            _ => ::core::option::Option::None,
        }
    }
    #[inline]
    fn watch(&self, __mode: RelaySwitched, __surface: usize) -> ::hybrid::Watch {
        match __surface {
            0usize => return ::hybrid::Watch::Either,
            _ => {}
        }
        let __mode: RelayMode = __mode.mode;
        match __mode {
            RelayMode::On => {
                match __surface {
                    _ => ::hybrid::Watch::Ignore,
                }
            }
        }
    }
    #[allow(unused_variables, unused_mut, unreachable_code)]
    fn transition(
        &self,
        __mode: RelaySwitched,
        __surface: usize,
        __direction: ::hybrid::Direction,
        t: f64,
        __x: &::hybrid::State<1usize>,
    ) -> ::hybrid::Transition<RelaySwitched, 1usize> {
        let a: f64 = self.a;
        let x: f64 = __x[0usize];
        let __hybrid_switched: RelaySwitched = __mode;
        let __mode: RelayMode = __hybrid_switched.mode;
        let __hybrid_t: f64 = t;
        let __hybrid_sign_s: f64 = __hybrid_switched.__hybrid_sign(0usize);
        match __surface {
            0usize => {
                let __hybrid_next = __hybrid_switched
                    .with_side(0usize, ::hybrid::Side::after(__direction));
                return if __hybrid_next != __hybrid_switched {
                    ::hybrid::Transition::Switch(__hybrid_next)
                } else {
                    ::hybrid::Transition::None
                };
            }
            _ => {}
        }
        match __mode {
            RelayMode::On => {
                match __surface {
                    _ => ::hybrid::Transition::None,
                }
            }
        }
    }
    fn visit_parameters(&self, visit: &mut dyn FnMut(&'static str, f64)) {
        visit("a", self.a);
        let _ = visit;
    }
    fn surface_name(&self, i: usize) -> ::core::option::Option<&'static str> {
        Self::SURFACE_NAMES.get(i).copied()
    }
}
