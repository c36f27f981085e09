//! The lighting equation of OpenGL 1.5 §2.14.1 as shader code, for one face: written once,
//! with every quantity either a literal (`--bake`) or an expression (`--uniforms`).

use super::dialect::{float, Code, Dialect};
use super::Match;

/// A quantity: a literal known when the shader is generated, or code evaluated by it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Q {
    Lit(Vec<f32>),
    Code(String),
}

impl Q {
    pub(crate) fn code(&self, d: Dialect) -> String {
        match self {
            Q::Lit(v) if v.len() == 1 => float(v[0]),
            Q::Lit(v) => d.lit_vec(v),
            Q::Code(c) => c.clone(),
        }
    }

    fn is(&self, x: f32) -> bool {
        matches!(self, Q::Lit(v) if v.iter().all(|&y| y == x))
    }

    /// The first three components (`.xyz` of a vec4).
    pub(crate) fn rgb(&self) -> Q {
        match self {
            Q::Lit(v) => Q::Lit(v[..3].to_vec()),
            Q::Code(c) => Q::Code(format!("{c}.xyz")),
        }
    }

    /// The fourth component.
    pub(crate) fn alpha(&self) -> Q {
        match self {
            Q::Lit(v) => Q::Lit(vec![v[3]]),
            Q::Code(c) => Q::Code(format!("{c}.w")),
        }
    }
}

/// `a * b`, folded when both are known (component-wise; a scalar broadcasts) and dropped when
/// either is a known 0 or 1.
pub(crate) fn mul(d: Dialect, a: &Q, b: &Q) -> Q {
    match (a, b) {
        (Q::Lit(x), Q::Lit(y)) => {
            let n = x.len().max(y.len());
            let at = |v: &Vec<f32>, i: usize| if v.len() == 1 { v[0] } else { v[i] };
            Q::Lit((0..n).map(|i| at(x, i) * at(y, i)).collect())
        }
        _ if a.is(1.0) => b.clone(),
        _ if b.is(1.0) => a.clone(),
        _ => Q::Code(format!("{} * {}", paren(&a.code(d)), paren(&b.code(d)))),
    }
}

fn paren(c: &str) -> String {
    if c.chars()
        .all(|ch| ch.is_alphanumeric() || ch == '_' || ch == '.')
        || (c.ends_with(')') && !c.starts_with('(') && balanced_call(c))
    {
        c.to_owned()
    } else {
        format!("({c})")
    }
}

/// `f(…)` whose outer parentheses are the call's own.
fn balanced_call(c: &str) -> bool {
    let Some(open) = c.find('(') else {
        return false;
    };
    if !c[..open]
        .chars()
        .all(|ch| ch.is_alphanumeric() || ch == '_' || ch == '<' || ch == '>')
    {
        return false;
    }
    let mut depth = 0;
    for (i, ch) in c.char_indices().skip(open) {
        match ch {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 && i != c.len() - 1 {
                    return false;
                }
            }
            _ => {}
        }
    }
    true
}

/// A fact: known when generating, or a condition the shader tests.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Known {
    Yes,
    No,
    Run(String),
}

/// One light's quantities, eye space (§2.14.1's names).
pub(crate) struct LightQ {
    /// How the comments name it.
    pub(crate) label: String,
    /// `w = 0`.
    pub(crate) infinite: Known,
    /// `VP_pli` of a light at infinity: the unit direction of `P_pli`.
    pub(crate) direction: Q,
    /// `P_pli / w` (vec3).
    pub(crate) point: Q,
    /// `c_rli ≠ 180`.
    pub(crate) spot: Known,
    /// `ŝ_dli` (unit vec3), `cos(c_rli)`, `s_rli`.
    pub(crate) spot_direction: Q,
    pub(crate) cos_cutoff: Q,
    pub(crate) spot_exponent: Q,
    /// `k_0i`, `k_1i`, `k_2i` (vec3).
    pub(crate) attenuation: Q,
    /// Mesa's ffvertex_prog computes an attenuation factor for this light (D1).
    pub(crate) mesa_attenuated: Known,
    /// `a_cli`, `d_cli`, `s_cli` (vec3).
    pub(crate) ambient: Q,
    pub(crate) diffuse: Q,
    pub(crate) specular: Q,
}

/// One face's material after colour material (vec4 colours, scalar shininess).
pub(crate) struct MatQ {
    pub(crate) emission: Q,
    pub(crate) ambient: Q,
    pub(crate) diffuse: Q,
    pub(crate) specular: Q,
    pub(crate) shininess: Q,
}

/// What the equation needs besides lights and material.
pub(crate) struct Scene {
    /// `a_cs` (vec3).
    pub(crate) global_ambient: Q,
    /// `GL_SEPARATE_SPECULAR_COLOR`.
    pub(crate) separate_specular: Known,
    /// Mesa's "every active face has shininess 0" key bit (D1), for `--match mesa`.
    pub(crate) mesa_zero_shininess: Known,
    pub(crate) matching: Match,
}

/// The term of one light, accumulating into `primary` (`a + d`) and `specular`; the
/// variables `P_e`, `n` and `VP_e` are in scope.
pub(crate) fn light(code: &mut Code, d: Dialect, l: &LightQ, m: &MatQ, s: &Scene) {
    let v3 = |x: &str| d.vec(3, x);
    code.comment(&l.label);
    // VP_pli and att_i.
    let positional = |code: &mut Code, assign: bool| {
        code.comment("VP_pli: the unit vector from the vertex to the light, and its length");
        code.line(d.let_("vec3", "d_i", &format!("{} - P_e", paren(&l.point.code(d)))));
        code.line(d.let_("float", "dist_i", "length(d_i)"));
        let vp = "d_i / dist_i";
        if assign {
            code.line(format!("VP = {vp};"));
        } else {
            code.line(d.let_("vec3", "VP", vp));
        }
        let att_one = l.attenuation.is(0.0)
            || matches!(&l.attenuation, Q::Lit(v) if v[..] == [1.0, 0.0, 0.0]);
        if att_one {
            if assign {
                code.line("att = 1.0;");
            }
            return false;
        }
        code.comment("att_i = 1 / (k_0i + k_1i |VP_pli| + k_2i |VP_pli|^2)");
        let e = match &l.attenuation {
            Q::Lit(k) => {
                // The known factors, the zero ones left out.
                let mut terms = Vec::new();
                if k[0] != 0.0 {
                    terms.push(float(k[0]));
                }
                if k[1] != 0.0 {
                    terms.push(format!("{} * dist_i", float(k[1])));
                }
                if k[2] != 0.0 {
                    terms.push(format!("{} * dist_i * dist_i", float(k[2])));
                }
                format!("1.0 / ({})", terms.join(" + "))
            }
            Q::Code(k) => {
                let k = paren(k);
                format!("1.0 / ({k}.x + {k}.y * dist_i + {k}.z * dist_i * dist_i)")
            }
        };
        if assign {
            code.line(format!("att = {e};"));
        } else {
            code.line(d.let_("float", "att", &e));
        }
        true
    };
    let has_att = match &l.infinite {
        Known::Yes => {
            code.comment("VP_pli: the light's direction (w = 0: at infinity, att_i = 1)");
            code.line(d.let_("vec3", "VP", &l.direction.code(d)));
            false
        }
        Known::No => positional(code, false),
        Known::Run(c) => {
            code.line(d.var("vec3", "VP", &l.direction.code(d)));
            code.comment("att_i = 1 for a light at infinity (w = 0)");
            code.line(d.var("float", "att", "1.0"));
            code.open(format!("if (!({c})) {{"));
            positional(code, true);
            code.close("}");
            true
        }
    };
    // spot_i
    let spot_body = |code: &mut Code, assign: bool| {
        code.comment("spot_i = (-VP_pli . s_dli)^s_rli inside the cone (cos c_rli), else 0");
        code.line(d.let_(
            "float",
            "c_i",
            &format!("dot(-VP, {})", l.spot_direction.code(d)),
        ));
        let test = match s.matching {
            Match::Spec => ">=",
            Match::Mesa => ">", // D3: Mesa tests strictly, with a float cos
        };
        let e = d.select(
            &format!("c_i {test} {}", l.cos_cutoff.code(d)),
            &format!("illum_pow(max(c_i, 0.0), {})", l.spot_exponent.code(d)),
            "0.0",
        );
        if assign {
            code.line(format!("spot = {e};"));
        } else {
            code.line(d.let_("float", "spot", &e));
        }
    };
    let has_spot = match &l.spot {
        Known::Yes => {
            spot_body(code, false);
            true
        }
        Known::No => false,
        Known::Run(c) => {
            code.line(d.var("float", "spot", "1.0"));
            code.open(format!("if ({c}) {{"));
            spot_body(code, true);
            code.close("}");
            true
        }
    };
    let k = match (has_att, has_spot) {
        (false, false) => Q::Lit(vec![1.0]),
        (true, false) => Q::Code("att".into()),
        (false, true) => Q::Code("spot".into()),
        (true, true) => Q::Code("att * spot".into()),
    };
    code.comment("n.VP_pli, and h_i = VP_pli + VP_e normalized: n.h_i");
    code.line(d.let_("float", "n_VP", "dot(n, VP)"));
    code.line(d.let_("float", "n_h", "dot(n, normalize(VP + VP_e))"));
    // f_i (n.h)^s_rm
    let pow_spec = format!("illum_pow(max(n_h, 0.0), {})", m.shininess.code(d));
    let f_spec = match s.matching {
        Match::Spec => {
            code.comment("f_i (n.h_i)^s_rm, with f_i = 1 where n.VP_pli > 0, else 0");
            d.select("n_VP > 0.0", &pow_spec, "0.0")
        }
        Match::Mesa => mesa_specular(code, d, l, m, s, &pow_spec),
    };
    code.line(d.let_("float", "spec", &f_spec));
    // The sums.
    let a = mul(d, &m.ambient.rgb(), &l.ambient);
    let dd = mul(d, &m.diffuse.rgb(), &l.diffuse);
    let ss = mul(d, &m.specular.rgb(), &l.specular);
    let mut terms = Vec::new();
    if !a.is(0.0) {
        terms.push(a.code(d));
    }
    if !dd.is(0.0) {
        terms.push(format!("max(n_VP, 0.0) * {}", paren(&dd.code(d))));
    }
    if !terms.is_empty() {
        code.comment("att_i spot_i (a_cm a_cli + (n.VP_pli) d_cm d_cli)");
        let sum = terms.join(" + ");
        let sum = if terms.len() > 1 {
            format!("({sum})")
        } else {
            paren(&sum)
        };
        code.line(format!("primary = primary + {};", mul_code(d, &k, &sum)));
    }
    if !ss.is(0.0) {
        code.comment("att_i spot_i f_i (n.h_i)^s_rm s_cm s_cli");
        let t = mul_code(d, &k, &format!("spec * {}", paren(&ss.code(d))));
        code.line(format!("specular = specular + {t};"));
    }
    let _ = v3;
}

fn mul_code(d: Dialect, k: &Q, rest: &str) -> String {
    if k.is(1.0) {
        rest.to_owned()
    } else {
        format!("{} * {rest}", paren(&k.code(d)))
    }
}

/// The specular factor as Mesa's fixed-function vertex program computes it
/// (tools/gl-reference/DEVIATIONS.md, D1 and D2).
fn mesa_specular(
    code: &mut Code,
    d: Dialect,
    l: &LightQ,
    m: &MatQ,
    s: &Scene,
    pow_spec: &str,
) -> String {
    // D1: with every active face's shininess 0, Mesa puts n.L where n.h should be; a light
    // with an attenuation factor then gets LIT's (n.L)^(n.L), the others 1.
    let d1_light = d.select("n_VP > 0.0", "pow(n_VP, n_VP)", "0.0");
    let d1_other = d.select("n_VP > 0.0", "1.0", "0.0");
    let d1 = match &l.mesa_attenuated {
        Known::Yes => d1_light,
        Known::No => d1_other,
        Known::Run(c) => d.select(c, &d1_light, &d1_other),
    };
    // D2: otherwise LIT's pow(0, 0) is 0 where n.h <= 0 and the face's shininess is 0.
    let d2 = d.select(
        &format!(
            "n_VP > 0.0 && !(n_h <= 0.0 && {} == 0.0)",
            m.shininess.code(d)
        ),
        pow_spec,
        "0.0",
    );
    code.comment("f_i (n.h_i)^s_rm as Mesa computes it (--match mesa; DEVIATIONS.md D1, D2)");
    match &s.mesa_zero_shininess {
        Known::Yes => d1,
        Known::No => d2,
        Known::Run(c) => d.select(c, &d1, &d2),
    }
}
