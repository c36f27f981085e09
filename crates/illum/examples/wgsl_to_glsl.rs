//! Validate a WGSL module with naga and write its two entry points as GLSL 3.30 core, with
//! naga's names for the uniform blocks, so a GL harness can run the module:
//!
//! ```text
//! cargo run -p illum --example wgsl_to_glsl -- illum.wgsl OUT_DIR
//! ```
//!
//! writes `OUT_DIR/illum.vert`, `OUT_DIR/illum.frag` and `OUT_DIR/reflection.json`
//! (`{"vertex": {"illum_State": "<block name>", …}, "fragment": {…}}`). Exit status 2 when
//! naga rejects the module.

use naga::back::glsl;
use naga::valid::{Capabilities, ValidationFlags, Validator};
use std::collections::BTreeMap;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let [_, input, out] = &args[..] else {
        eprintln!("usage: wgsl_to_glsl MODULE.wgsl OUT_DIR");
        return ExitCode::from(2);
    };
    let text = match std::fs::read_to_string(input) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{input}: {e}");
            return ExitCode::from(2);
        }
    };
    let module = match naga::front::wgsl::parse_str(&text) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{}", e.emit_to_string_with_path(&text, input));
            return ExitCode::from(2);
        }
    };
    let info = match Validator::new(ValidationFlags::all(), Capabilities::empty()).validate(&module)
    {
        Ok(i) => i,
        Err(e) => {
            eprintln!("{}", e.emit_to_string_with_path(&text, input));
            return ExitCode::from(2);
        }
    };
    let mut reflection = BTreeMap::new();
    for (stage, entry, file) in [
        (naga::ShaderStage::Vertex, "illum_vertex", "illum.vert"),
        (naga::ShaderStage::Fragment, "illum_fragment", "illum.frag"),
    ] {
        let options = glsl::Options {
            version: glsl::Version::Desktop(330),
            writer_flags: glsl::WriterFlags::empty(),
            ..glsl::Options::default()
        };
        let pipeline = glsl::PipelineOptions {
            shader_stage: stage,
            entry_point: entry.to_owned(),
            multiview: None,
        };
        let mut source = String::new();
        let mut writer = match glsl::Writer::new(
            &mut source,
            &module,
            &info,
            &options,
            &pipeline,
            naga::proc::BoundsCheckPolicies::default(),
        ) {
            Ok(w) => w,
            Err(e) => {
                eprintln!("{input}: {entry}: {e}");
                return ExitCode::from(2);
            }
        };
        let refl = match writer.write() {
            Ok(r) => r,
            Err(e) => {
                eprintln!("{input}: {entry}: {e}");
                return ExitCode::from(2);
            }
        };
        let mut blocks = BTreeMap::new();
        for (handle, name) in &refl.uniforms {
            let var = &module.global_variables[*handle];
            if let Some(n) = &var.name {
                blocks.insert(n.clone(), name.clone());
            }
        }
        reflection.insert(
            if stage == naga::ShaderStage::Vertex {
                "vertex"
            } else {
                "fragment"
            },
            blocks,
        );
        let path = std::path::Path::new(out).join(file);
        if let Err(e) = std::fs::write(&path, source) {
            eprintln!("{}: {e}", path.display());
            return ExitCode::from(1);
        }
    }
    let path = std::path::Path::new(out).join("reflection.json");
    let json = format!("{reflection:?}");
    let _ = json;
    let mut s = String::from("{");
    for (i, (stage, blocks)) in reflection.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        s.push_str(&format!("\"{stage}\": {{"));
        let parts: Vec<String> = blocks
            .iter()
            .map(|(k, v)| format!("\"{k}\": \"{v}\""))
            .collect();
        s.push_str(&parts.join(", "));
        s.push('}');
    }
    s.push_str("}\n");
    if let Err(e) = std::fs::write(&path, s) {
        eprintln!("{}: {e}", path.display());
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}
