//! Unit tests of the pipeline outside the compiler: the macro never panics, whatever the
//! tokens, and the expansion of a reference model is kept as a readable snapshot.

use crate::expand_model;
use proc_macro2::TokenStream;
use proptest::prelude::*;

const BALL: &str = r#"
    /// A ball bouncing on a floor.
    pub model BouncingBall {
        /// Gravity.
        param g: f64 = 9.81;
        /// Restitution.
        param e: f64 = 0.8;
        state height, velocity;
        surface floor = height;
        mode Flight {
            d(height) = velocity;
            d(velocity) = -g;
            on floor falling => Flight { velocity = -e * velocity; }
            zeno floor => Rest { height = 0.0; velocity = 0.0; }
        }
        mode Rest {
            d(height) = 0.0;
            d(velocity) = 0.0;
        }
    }
"#;

const RELAY: &str = r#"
    model Relay {
        param k: f64 = 1.0;
        state x, y;
        surface s = x - k * y;
        surface r = y;
        mode A where s < 0, r < 0 { let a = 1.0; d(x) = a; d(y) = 1.0; }
        mode B where s > 0 && r < 0 { d(x) = -1.0; d(y) = 1.0; }
        mode C where r > 0 {
            d(x) = 0.0; d(y) = -1.0;
            on s either if x > 0.0 => A { let z = y; x = -z; y = -1.0; }
        }
    }
"#;

fn tokens(src: &str) -> TokenStream {
    src.parse().expect("valid tokens")
}

/// The expansion, checked to be valid Rust and pretty-printed.
fn pretty(src: &str) -> String {
    let out = expand_model(tokens(src));
    let file: syn::File = syn::parse2(out).expect("the expansion parses as items");
    prettyplease::unparse(&file)
}

#[test]
fn reference_models_expand_to_valid_items() {
    for src in [BALL, RELAY] {
        let text = pretty(src);
        assert!(text.contains("impl ::hybrid::Model<2"), "{text}");
        assert!(!text.contains("compile_error"), "{text}");
    }
}

/// With `crate = path;` every path into the crate goes through `path`, and none through
/// `::hybrid`.
#[test]
fn a_crate_path_item_roots_every_generated_path() {
    let src = BALL.replacen(
        "pub model BouncingBall {",
        "pub model BouncingBall { crate = ::sim;",
        1,
    );
    let text = pretty(&src);
    assert!(text.contains("impl ::sim::Model<2"), "{text}");
    assert!(text.contains("::sim::State<2usize>"), "{text}");
    assert!(!text.contains("hybrid::"), "{text}");
}

/// The placeholder root is a name no model can declare, not even as a mode (where it would
/// appear in generated paths as `ModelMode::__hybrid_root`).
#[test]
fn names_beginning_with_two_underscores_are_reserved_for_modes_too() {
    let src = BALL.replace("Rest", "__hybrid_root");
    let out = expand_model(tokens(&src)).to_string();
    assert!(
        out.contains("compile_error") && out.contains("`__hybrid_root` is reserved"),
        "{out}"
    );
}

/// `filippov_point` gets one fused arm per surface and ordered pair of region modes that meet
/// across it, and no arm for modes that cannot meet there.
#[test]
fn fused_filippov_arms_cover_the_neighbouring_pairs() {
    let text = pretty(RELAY).split_whitespace().collect::<String>();
    let arm = |s: usize, a: &str, b: &str| format!("({s}usize,RelayMode::{a},RelayMode::{b})=>");
    let mut expected = Vec::new();
    for (s, a, b) in [(0, "A", "B"), (1, "A", "C"), (1, "B", "C")] {
        expected.push(arm(s, a, b));
        expected.push(arm(s, b, a));
    }
    for e in &expected {
        assert!(text.contains(e.as_str()), "missing {e}");
    }
    for (s, a, b) in [(0, "A", "C"), (0, "B", "C"), (1, "A", "B"), (0, "A", "A")] {
        assert!(
            !text.contains(arm(s, a, b).as_str()),
            "unexpected {}",
            arm(s, a, b)
        );
    }
}

/// `hybrid-macros/snapshots/bouncing_ball.rs` holds the expansion of [`BALL`]: what a user's
/// model becomes. Regenerate with `UPDATE_SNAPSHOTS=1 cargo test -p hybrid-macros`.
#[test]
fn expansion_snapshot() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/snapshots/bouncing_ball.rs");
    let text = pretty(BALL);
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(path, &text).unwrap();
    }
    let stored = std::fs::read_to_string(path).expect("snapshot exists");
    assert_eq!(
        stored, text,
        "expansion changed: review and regenerate the snapshot"
    );
}

/// A relay with a switch: `sign(s)` of a declared surface.
const SWITCHED_RELAY: &str = "
    model Relay {
        param a: f64 = 0.5;
        state x;
        surface s = x;
        mode On { d(x) = -sign(s) + a; }
    }";

/// `hybrid-macros/snapshots/relay_switch.rs` holds the expansion of [`SWITCHED_RELAY`]: a model with a
/// switch (its `Switched` mode type, the sign bound from the mode's bits, the crossing that
/// flips it). Regenerate with `UPDATE_SNAPSHOTS=1 cargo test -p hybrid-macros`.
#[test]
fn switch_expansion_snapshot() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/snapshots/relay_switch.rs");
    let text = pretty(SWITCHED_RELAY);
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(path, &text).unwrap();
    }
    let stored = std::fs::read_to_string(path).expect("snapshot exists");
    assert_eq!(
        stored, text,
        "expansion changed: review and regenerate the snapshot"
    );
    assert!(text.contains("let __hybrid_sign_s: f64 = __hybrid_switched.__hybrid_sign(0usize);"));
}

/// Broken inputs that have tripped macros elsewhere; each must give errors, not a panic.
#[test]
fn corpus_of_broken_inputs_gives_errors() {
    let corpus = [
        "",
        "model",
        "model X",
        "model X { state }",
        "model X { state ; }",
        "model X { state a,, b; }",
        "model X { param : f64 = 1; }",
        "model X { param p f64 = 1; }",
        "model X { param p: = 1; }",
        "model X { surface = 1; }",
        "model X { surface s; }",
        "model X { mode {} }",
        "model X { mode A where {} }",
        "model X { mode A where s {} }",
        "model X { mode A where s < {} }",
        "model X { mode A where s < 0, {} }",
        "model X { state a; mode A { d() = 1.0; } }",
        "model X { state a; mode A { d(a, b) = 1.0; } }",
        "model X { state a; mode A { d(a) 1.0; } }",
        "model X { state a; mode A { d(a) = ; } }",
        "model X { state a; mode A { on } }",
        "model X { state a; mode A { on s } }",
        "model X { state a; mode A { on s rising } }",
        "model X { state a; mode A { on s rising => } }",
        "model X { state a; mode A { on s rising => B } }",
        "model X { state a; mode A { on s rising => B { a } } }",
        "model X { state a; mode A { on s rising if => B {} } }",
        "model X { state a; mode A { zeno => B {} } }",
        "model X { state a; mode A { let = 1; } }",
        "model X { state a; mode A { d(a) = 1.0; } } extra",
        "model X { state a; mode A { d(a) = 1.0; } } model Y {}",
        "model X { state a; mode A { d(a) = 1.0; } mode A { d(a) = 1.0; } }",
        "pub(crate) model X { state a; mode A where a < 0 { } }",
        "model 1 {}",
    ];
    for src in corpus {
        let out = expand_model(tokens(src)).to_string();
        assert!(out.contains("compile_error"), "no error for {src:?}: {out}");
    }
}

/// The token texts of the reference models plus every keyword and punctuation of the grammar:
/// the vocabulary of the random inputs.
fn vocabulary() -> Vec<String> {
    let mut words: Vec<String> = [BALL, RELAY]
        .iter()
        .flat_map(|s| s.split_whitespace())
        .map(str::to_string)
        .collect();
    for w in [
        "model", "param", "state", "surface", "mode", "where", "on", "zeno", "d", "let", "if",
        "rising", "falling", "either", "=>", "=", ";", ":", ",", "<", ">", "&&", "0", "1.0", "f64",
        "(", ")", "{", "}", "[", "]", "#", "pub", "t", "-", "*",
    ] {
        words.push(w.to_string());
    }
    words
}

/// Deletes, duplicates, swaps and inserts tokens of a valid model.
fn mutate(base: &[String], edits: &[(u8, usize, usize)], vocab: &[String]) -> String {
    let mut toks: Vec<String> = base.to_vec();
    for &(op, a, b) in edits {
        if toks.is_empty() {
            break;
        }
        let i = a % toks.len();
        match op % 4 {
            0 => {
                toks.remove(i);
            }
            1 => {
                let t = toks[i].clone();
                toks.insert(i, t);
            }
            2 => {
                let j = b % toks.len();
                toks.swap(i, j);
            }
            _ => toks.insert(i, vocab[b % vocab.len()].clone()),
        }
    }
    toks.join(" ")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    /// Mutated models: whatever lexes is expanded without a panic (an `Err` from the lexer,
    /// for unbalanced delimiters, never reaches a macro).
    #[test]
    fn mutated_models_never_panic(
        which in 0..2usize,
        edits in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..8),
    ) {
        let vocab = vocabulary();
        let base: Vec<String> = [BALL, RELAY][which].split_whitespace().map(str::to_string).collect();
        let src = mutate(&base, &edits, &vocab);
        if let Ok(ts) = src.parse::<TokenStream>() {
            let _ = expand_model(ts);
        }
    }

    /// Random token soup from the vocabulary.
    #[test]
    fn token_soup_never_panics(picks in proptest::collection::vec(any::<usize>(), 0..60)) {
        let vocab = vocabulary();
        let src: Vec<&str> = picks.iter().map(|&i| vocab[i % vocab.len()].as_str()).collect();
        if let Ok(ts) = src.join(" ").parse::<TokenStream>() {
            let _ = expand_model(ts);
        }
    }
}

const TANK: &str = r#"
    model Tank {
        param rb: f64 = 1.0;
        param i: f64 = 0.5;
        param c: f64 = 15.0;
        param fin: f64 = 0.25;
        param lth: f64 = 0.15;
        state level, momentum;
        surface overflow = level - lth;
        mode Closed where overflow < 0 {
            let inflow = fin * 1.0;
            d(level) = -level / (rb * c) + inflow / c;
            d(momentum) = -0.5 / i * momentum;
        }
        mode Open where overflow > 0 {
            let inflow = fin * 1.0;
            d(level) = -momentum / (i * c) - level / (rb * c) + inflow / c;
            d(momentum) = -0.5 / i * momentum + level;
        }
    }
"#;

/// `filippov_velocity` subtracts the fields symbolically: the shared terms (and the `let`) drop
/// out of `fα − fβ`, and `1/(−dn)` of the single quotient left is the inverted quotient.
#[test]
fn symbolic_velocity_cancels_shared_terms() {
    let velocity_fn = |src: &str| {
        let text = pretty(src).split_whitespace().collect::<String>();
        let after = text
            .split("fnfilippov_velocity")
            .nth(1)
            .expect("velocity fn");
        after
            .split("fnfilippov_point")
            .next()
            .unwrap_or("")
            .to_string()
    };
    let tank = velocity_fn(TANK);
    let open_closed = tank
        .split("(0usize,TankMode::Open,TankMode::Closed)=>")
        .nth(1)
        .expect("the velocity arm of Open|Closed");
    for expected in [
        "let__hybrid_e0:f64=-(momentum/(i*c));",
        "let__hybrid_e1:f64=(level);",
        "(i*c),momentum,",
    ] {
        assert!(open_closed.contains(expected), "missing {expected}");
    }
    // The relay's modes bind different `let`s across `s`: no symbolic arm for that pair.
    let velocity = velocity_fn(RELAY);
    assert!(!velocity.contains("(0usize,RelayMode::A,RelayMode::B)=>"));
    assert!(velocity.contains("(1usize,RelayMode::B,RelayMode::C)=>"));
}
