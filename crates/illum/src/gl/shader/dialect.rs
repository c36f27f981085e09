//! The five shading languages as one small syntax: types, declarations, functions, the
//! interface's inputs and outputs. The lighting code is written once against it.

use super::Target;
use std::fmt::Write;

/// Lines of code with indentation.
#[derive(Default)]
pub(crate) struct Code {
    text: String,
    depth: usize,
}

impl Code {
    /// One line at the current depth (an empty `line` gives an empty line).
    pub(crate) fn line(&mut self, line: impl AsRef<str>) {
        let line = line.as_ref();
        if line.is_empty() {
            self.text.push('\n');
            return;
        }
        for _ in 0..self.depth {
            self.text.push_str("    ");
        }
        self.text.push_str(line);
        self.text.push('\n');
    }

    /// A line that opens a block (`… {`); the following lines are indented.
    pub(crate) fn open(&mut self, line: impl AsRef<str>) {
        self.line(line);
        self.depth += 1;
    }

    /// Close the innermost block with `close` (`}` or `};`).
    pub(crate) fn close(&mut self, close: &str) {
        self.depth = self.depth.saturating_sub(1);
        self.line(close);
    }

    /// `} else {`: closes a block and opens the next at the same depth.
    pub(crate) fn reopen(&mut self, line: &str) {
        self.depth = self.depth.saturating_sub(1);
        self.line(line);
        self.depth += 1;
    }

    /// `// text`, one comment line per line of `text`.
    pub(crate) fn comment(&mut self, text: &str) {
        for l in text.lines() {
            self.line(format!("// {l}"));
        }
    }

    pub(crate) fn finish(self) -> String {
        self.text
    }
}

/// How a language spells what the generator needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Dialect {
    pub(crate) target: Target,
}

impl Dialect {
    pub(crate) fn wgsl(self) -> bool {
        self.target == Target::Wgsl
    }

    /// GLSL 1.20 and ES 1.00: `attribute`/`varying`, `gl_FragColor`, no uniform blocks.
    pub(crate) fn legacy(self) -> bool {
        matches!(self.target, Target::Glsl120 | Target::Es100)
    }

    /// A type in this language, from its GLSL name.
    pub(crate) fn ty(self, glsl: &str) -> String {
        if !self.wgsl() {
            return glsl.to_owned();
        }
        match glsl {
            "float" => "f32".to_owned(),
            "int" => "i32".to_owned(),
            "bool" => "bool".to_owned(),
            "vec2" | "vec3" | "vec4" => format!("{glsl}<f32>"),
            "ivec4" => "vec4<i32>".to_owned(),
            "mat3" => "mat3x3<f32>".to_owned(),
            "mat4" => "mat4x4<f32>".to_owned(),
            other => other.to_owned(),
        }
    }

    /// A mutable local: `vec3 x = e;` or `var x: vec3<f32> = e;`.
    pub(crate) fn var(self, ty: &str, name: &str, init: &str) -> String {
        if self.wgsl() {
            format!("var {name}: {} = {init};", self.ty(ty))
        } else {
            format!("{ty} {name} = {init};")
        }
    }

    /// An immutable local: `float x = e;` or `let x: f32 = e;`.
    pub(crate) fn let_(self, ty: &str, name: &str, init: &str) -> String {
        if self.wgsl() {
            format!("let {name}: {} = {init};", self.ty(ty))
        } else {
            format!("{ty} {name} = {init};")
        }
    }

    /// `c ? a : b`.
    pub(crate) fn select(self, c: &str, a: &str, b: &str) -> String {
        if self.wgsl() {
            format!("select({b}, {a}, {c})")
        } else {
            format!("({c} ? {a} : {b})")
        }
    }

    /// A vector constructor from components: `vec3(a, b, c)` / `vec3<f32>(a, b, c)`.
    pub(crate) fn vec(self, n: usize, parts: &str) -> String {
        format!("{}({parts})", self.ty(&format!("vec{n}")))
    }

    /// A float vector literal.
    pub(crate) fn lit_vec(self, v: &[f32]) -> String {
        if v.iter().all(|&x| x.to_bits() == v[0].to_bits()) {
            return self.vec(v.len(), &float(v[0]));
        }
        let parts: Vec<String> = v.iter().map(|&x| float(x)).collect();
        self.vec(v.len(), &parts.join(", "))
    }

    /// The head of a function: `vec3 f(vec3 a) {` or `fn f(a: vec3<f32>) -> vec3<f32> {`.
    pub(crate) fn func(self, ret: &str, name: &str, params: &[(&str, &str)]) -> String {
        if self.wgsl() {
            let p: Vec<String> = params
                .iter()
                .map(|(t, n)| format!("{n}: {}", self.ty(t)))
                .collect();
            if ret == "void" {
                format!("fn {name}({}) {{", p.join(", "))
            } else {
                format!("fn {name}({}) -> {} {{", p.join(", "), self.ty(ret))
            }
        } else {
            let p: Vec<String> = params.iter().map(|(t, n)| format!("{t} {n}")).collect();
            format!("{ret} {name}({}) {{", p.join(", "))
        }
    }

    /// A struct declaration.
    pub(crate) fn struct_decl(self, code: &mut Code, name: &str, members: &[(&str, &str, &str)]) {
        code.open(format!("struct {name} {{"));
        for (ty, member, note) in members {
            let note = if note.is_empty() {
                String::new()
            } else {
                format!("  // {note}")
            };
            if self.wgsl() {
                // `@location(0) vec4` → `@location(0) illum_Position: vec4<f32>`
                let (attr, ty): (String, &str) = match ty.rsplit_once(' ') {
                    Some((attr, ty)) => (format!("{attr} "), ty),
                    None => (String::new(), ty),
                };
                let ty = match ty {
                    "vec4" | "vec3" | "vec2" | "float" | "int" | "mat3" | "mat4" | "ivec4" => {
                        self.ty(ty)
                    }
                    other => other.to_owned(),
                };
                code.line(format!("{attr}{member}: {ty},{note}"));
            } else {
                code.line(format!("{ty} {member};{note}"));
            }
        }
        code.close(if self.wgsl() { "}" } else { "};" });
    }

    /// A `for` loop over the lights `0..count` (at most `max`), written so that GLSL ES 1.00
    /// accepts it (a constant bound and a `break`).
    pub(crate) fn light_loop(self, code: &mut Code, max: usize, count: &str) {
        if self.wgsl() {
            code.open(format!("for (var i: i32 = 0; i < {max}; i++) {{"));
        } else {
            code.open(format!("for (int i = 0; i < {max}; i++) {{"));
        }
        code.line(format!("if (i >= {count}) {{ break; }}"));
    }

    /// The `#version` line (and precision for the ES targets); nothing for WGSL.
    pub(crate) fn preamble(self, code: &mut Code, fragment: bool) {
        match self.target {
            Target::Glsl330 => code.line("#version 330 core"),
            Target::Glsl120 => code.line("#version 120"),
            Target::Es300 => {
                code.line("#version 300 es");
                code.line("precision highp float;");
                code.line("precision highp int;");
            }
            Target::Es100 => {
                code.line("#version 100");
                if fragment {
                    code.comment(
                        "highp is needed for the colours to match fixed-function GL to 5e-5.",
                    );
                    code.line("#ifdef GL_FRAGMENT_PRECISION_HIGH");
                    code.line("precision highp float;");
                    code.line("precision highp int;");
                    code.line("#else");
                    code.line("precision mediump float;");
                    code.line("precision mediump int;");
                    code.line("#endif");
                } else {
                    code.line("precision highp float;");
                    code.line("precision highp int;");
                }
            }
            Target::Wgsl => {}
        }
    }

    /// A vertex input of the interface (`in`, `attribute`; WGSL: a member of the input).
    pub(crate) fn vertex_input_decl(self, code: &mut Code, ty: &str, name: &str, note: &str) {
        let kw = if self.legacy() { "attribute" } else { "in" };
        code.line(format!("{kw} {ty} {name};  // {note}"));
    }

    /// A vertex → fragment value: `out`/`in`, `varying`.
    pub(crate) fn varying_decl(self, code: &mut Code, fragment: bool, ty: &str, name: &str) {
        let kw = if self.legacy() {
            "varying"
        } else if fragment {
            "in"
        } else {
            "out"
        };
        code.line(format!("{kw} {ty} {name};"));
    }

    /// How the code reads an interface value: `illum_Normal` or `vin.illum_Normal`.
    pub(crate) fn input(self, name: &str) -> String {
        if self.wgsl() {
            format!("vin.{name}")
        } else {
            name.to_owned()
        }
    }

    /// How the vertex code writes an output, or the fragment code reads an input.
    pub(crate) fn varying(self, fragment: bool, name: &str) -> String {
        if self.wgsl() {
            format!("{}.{name}", if fragment { "fin" } else { "vout" })
        } else {
            name.to_owned()
        }
    }

    /// `gl_FrontFacing`.
    pub(crate) fn front_facing(self) -> &'static str {
        if self.wgsl() {
            "fin.front_facing"
        } else {
            "gl_FrontFacing"
        }
    }

    /// A uniform of the fixed interface (`illum_ModelView`, …).
    pub(crate) fn matrix(self, name: &str) -> String {
        if self.wgsl() {
            format!("illum_Transform.{name}")
        } else {
            name.to_owned()
        }
    }

    /// A member of the state block (`--uniforms`).
    pub(crate) fn state(self, name: &str) -> String {
        if self.wgsl() {
            format!("illum_State.{name}")
        } else {
            name.to_owned()
        }
    }
}

/// A float literal both GLSL and WGSL read back as the same `f32`.
pub(crate) fn float(x: f32) -> String {
    if x.is_nan() {
        return "(0.0 / 0.0)".to_owned();
    }
    if x.is_infinite() {
        return if x > 0.0 {
            "3.4028235e38"
        } else {
            "-3.4028235e38"
        }
        .to_owned();
    }
    let mut s = String::new();
    let _ = write!(s, "{x:?}");
    if !s.contains(['.', 'e']) {
        s.push_str(".0");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_literals_read_back() {
        assert_eq!(float(1.0), "1.0");
        assert_eq!(float(0.2), "0.2");
        assert_eq!(float(1e-7), "1e-7");
        assert_eq!(float(-3.0), "-3.0");
        assert_eq!(float(1e20), "1e20");
        for x in [0.1f32, 1.0 / 3.0, 123_456.79, 7.0e-12] {
            assert_eq!(float(x).parse::<f32>().unwrap(), x);
        }
    }

    #[test]
    fn wgsl_spells_glsl_types() {
        let d = Dialect {
            target: Target::Wgsl,
        };
        assert_eq!(d.var("vec3", "x", "y"), "var x: vec3<f32> = y;");
        assert_eq!(d.select("c", "a", "b"), "select(b, a, c)");
        assert_eq!(d.lit_vec(&[0.5, 0.5, 0.5]), "vec3<f32>(0.5)");
        let g = Dialect {
            target: Target::Glsl330,
        };
        assert_eq!(g.func("float", "f", &[("vec3", "a")]), "float f(vec3 a) {");
        assert_eq!(g.lit_vec(&[1.0, 0.0, 2.5]), "vec3(1.0, 0.0, 2.5)");
    }
}
