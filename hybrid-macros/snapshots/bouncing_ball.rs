/// A ball bouncing on a floor.
#[derive(Clone, Debug, PartialEq)]
pub struct BouncingBall {
    /// Gravity.
    pub g: f64,
    /// Restitution.
    pub e: f64,
}
impl ::core::default::Default for BouncingBall {
    fn default() -> Self {
        BouncingBall { g: 9.81, e: 0.8 }
    }
}
///Modes of [`BouncingBall`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BouncingBallMode {
    Flight,
    Rest,
}
impl ::core::fmt::Display for BouncingBallMode {
    fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
        f.write_str(
            match self {
                BouncingBallMode::Flight => "Flight",
                BouncingBallMode::Rest => "Rest",
            },
        )
    }
}
impl BouncingBall {
    ///Index of state `height` in the state vector.
    pub const HEIGHT: usize = 0usize;
    ///Index of state `velocity` in the state vector.
    pub const VELOCITY: usize = 1usize;
    ///Index of surface `floor`.
    pub const FLOOR: usize = 0usize;
    /// State names, in state-vector order.
    pub const STATE_NAMES: [&'static str; 2usize] = ["height", "velocity"];
    /// Surface names, in index order.
    pub const SURFACE_NAMES: [&'static str; 1usize] = ["floor"];
    /// Every mode, in declaration order.
    pub const MODES: [BouncingBallMode; 2usize] = [
        BouncingBallMode::Flight,
        BouncingBallMode::Rest,
    ];
    /// The state vector from its components, by name.
    #[allow(clippy::too_many_arguments)]
    pub fn state(height: f64, velocity: f64) -> ::hybrid::State<2usize> {
        ::hybrid::State::<2usize>::from([height, velocity])
    }
    ///Returns the model with `g` set to `value`.
    #[must_use]
    pub fn with_g(mut self, value: f64) -> Self {
        self.g = value;
        self
    }
    ///Returns the model with `e` set to `value`.
    #[must_use]
    pub fn with_e(mut self, value: f64) -> Self {
        self.e = value;
        self
    }
}
#[automatically_derived]
impl ::hybrid::Model<2usize, 1usize> for BouncingBall {
    type Mode = BouncingBallMode;
    #[inline]
    #[allow(unused_variables, clippy::let_and_return)]
    fn field(
        &self,
        __mode: BouncingBallMode,
        t: f64,
        __x: &::hybrid::State<2usize>,
    ) -> ::hybrid::State<2usize> {
        let g: f64 = self.g;
        let e: f64 = self.e;
        let height: f64 = __x[0usize];
        let velocity: f64 = __x[1usize];
        match __mode {
            BouncingBallMode::Flight => {
                let __hybrid_d0: f64 = velocity;
                let __hybrid_d1: f64 = -g;
                ::hybrid::State::<2usize>::from([__hybrid_d0, __hybrid_d1])
            }
            BouncingBallMode::Rest => {
                let __hybrid_d0: f64 = 0.0;
                let __hybrid_d1: f64 = 0.0;
                ::hybrid::State::<2usize>::from([__hybrid_d0, __hybrid_d1])
            }
        }
    }
    #[inline]
    #[allow(unused_variables, clippy::let_and_return)]
    fn surface(&self, __surface: usize, t: f64, __x: &::hybrid::State<2usize>) -> f64 {
        let g: f64 = self.g;
        let e: f64 = self.e;
        let height: f64 = __x[0usize];
        let velocity: f64 = __x[1usize];
        match __surface {
            0usize => {
                let __hybrid_h: f64 = height;
                __hybrid_h
            }
            _ => f64::NAN,
        }
    }
    /// Exact rates `dh/dt = ∂h/∂t + ∇h·f`, differentiated by the macro; the central
    /// difference for surfaces it cannot differentiate.
    #[inline]
    #[allow(unused_variables, unused_parens, clippy::all)]
    fn surface_rate(
        &self,
        __surface: usize,
        t: f64,
        __x: &::hybrid::State<2usize>,
        __f: &::hybrid::State<2usize>,
    ) -> f64 {
        let g: f64 = self.g;
        let e: f64 = self.e;
        let height: f64 = __x[0usize];
        let velocity: f64 = __x[1usize];
        match __surface {
            0usize => __f[0usize],
            _ => f64::NAN,
        }
    }
    /// `D r = ∂r/∂t dt + ∇r · w` of the rate `r = dh/dt|f_mode` on the guards of jumps,
    /// differentiated by the macro; `None` (the engine's difference) elsewhere.
    #[allow(unused_variables, unused_parens, unreachable_patterns, clippy::all)]
    fn rate_derivative(
        &self,
        __mode: BouncingBallMode,
        __surface: usize,
        t: f64,
        __x: &::hybrid::State<2usize>,
        __dt: f64,
        __w: &::hybrid::State<2usize>,
    ) -> ::core::option::Option<f64> {
        let g: f64 = self.g;
        let e: f64 = self.e;
        let height: f64 = __x[0usize];
        let velocity: f64 = __x[1usize];
        match __mode {
            BouncingBallMode::Flight => {
                let (__hybrid_fs, __hybrid_dfs): ([f64; 2usize], [f64; 2usize]) = {
                    let __hybrid_f0: f64 = velocity;
                    let __hybrid_df0: f64 = __w[1usize];
                    let __hybrid_f1: f64 = -g;
                    ([__hybrid_f0, __hybrid_f1], [__hybrid_df0, 0.0])
                };
                let [__hybrid_f0, __hybrid_f1] = __hybrid_fs;
                let [__hybrid_df0, __hybrid_df1] = __hybrid_dfs;
                match __surface {
                    0usize => ::core::option::Option::Some(__hybrid_df0),
                    _ => ::core::option::Option::None,
                }
            }
            _ => ::core::option::Option::None,
        }
    }
    #[inline]
    fn watch(&self, __mode: BouncingBallMode, __surface: usize) -> ::hybrid::Watch {
        match __mode {
            BouncingBallMode::Flight => {
                match __surface {
                    0usize => ::hybrid::Watch::Falling,
                    _ => ::hybrid::Watch::Ignore,
                }
            }
            BouncingBallMode::Rest => {
                match __surface {
                    _ => ::hybrid::Watch::Ignore,
                }
            }
        }
    }
    #[allow(unused_variables, unused_mut, unreachable_code)]
    fn transition(
        &self,
        __mode: BouncingBallMode,
        __surface: usize,
        __direction: ::hybrid::Direction,
        t: f64,
        __x: &::hybrid::State<2usize>,
    ) -> ::hybrid::Transition<BouncingBallMode, 2usize> {
        let g: f64 = self.g;
        let e: f64 = self.e;
        let height: f64 = __x[0usize];
        let velocity: f64 = __x[1usize];
        match __mode {
            BouncingBallMode::Flight => {
                match __surface {
                    0usize => {
                        if __direction == ::hybrid::Direction::Falling {
                            let __hybrid_reset_0: f64 = -e * velocity;
                            let mut __hybrid_next: ::hybrid::State<2usize> = *__x;
                            __hybrid_next[1usize] = __hybrid_reset_0;
                            return ::hybrid::Transition::Jump {
                                mode: BouncingBallMode::Flight,
                                state: __hybrid_next,
                            };
                        }
                        ::hybrid::Transition::None
                    }
                    _ => ::hybrid::Transition::None,
                }
            }
            BouncingBallMode::Rest => {
                match __surface {
                    _ => ::hybrid::Transition::None,
                }
            }
        }
    }
    #[allow(unused_variables, unused_mut, unreachable_code, unreachable_patterns)]
    fn impact_direction(
        &self,
        __mode: BouncingBallMode,
        __surface: usize,
        __direction: ::hybrid::Direction,
        t: f64,
        __x: &::hybrid::State<2usize>,
    ) -> ::core::option::Option<::hybrid::State<2usize>> {
        let g: f64 = self.g;
        let e: f64 = self.e;
        let height: f64 = __x[0usize];
        let velocity: f64 = __x[1usize];
        match __mode {
            BouncingBallMode::Flight => {
                match __surface {
                    0usize => {
                        if __direction == ::hybrid::Direction::Falling {
                            let mut __hybrid_d = ::hybrid::State::<2usize>::zeros();
                            __hybrid_d[1usize] = 1.0;
                            return ::core::option::Option::Some(__hybrid_d);
                        }
                        if __direction == ::hybrid::Direction::Falling {
                            let mut __hybrid_d = ::hybrid::State::<2usize>::zeros();
                            __hybrid_d[1usize] = 1.0;
                            return ::core::option::Option::Some(__hybrid_d);
                        }
                        ::core::option::Option::None
                    }
                    _ => ::core::option::Option::None,
                }
            }
            _ => ::core::option::Option::None,
        }
    }
    #[allow(unused_variables, unreachable_patterns)]
    fn at_zeno(
        &self,
        __mode: BouncingBallMode,
        __surface: usize,
        t: f64,
        __x: &::hybrid::State<2usize>,
    ) -> ::core::option::Option<(BouncingBallMode, ::hybrid::State<2usize>)> {
        let g: f64 = self.g;
        let e: f64 = self.e;
        let height: f64 = __x[0usize];
        let velocity: f64 = __x[1usize];
        match __mode {
            BouncingBallMode::Flight => {
                match __surface {
                    0usize => {
                        let __hybrid_reset_0: f64 = 0.0;
                        let __hybrid_reset_1: f64 = 0.0;
                        let mut __hybrid_next: ::hybrid::State<2usize> = *__x;
                        __hybrid_next[0usize] = __hybrid_reset_0;
                        __hybrid_next[1usize] = __hybrid_reset_1;
                        ::core::option::Option::Some((
                            BouncingBallMode::Rest,
                            __hybrid_next,
                        ))
                    }
                    _ => ::core::option::Option::None,
                }
            }
            _ => ::core::option::Option::None,
        }
    }
    fn visit_parameters(&self, visit: &mut dyn FnMut(&'static str, f64)) {
        visit("g", self.g);
        visit("e", self.e);
        let _ = visit;
    }
    fn surface_name(&self, i: usize) -> ::core::option::Option<&'static str> {
        Self::SURFACE_NAMES.get(i).copied()
    }
}
