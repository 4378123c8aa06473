//! `acoss model show FILE`: validate a model and print its channels and modes.

use crate::cli::{ModelArgs, ModelCommand};
use crate::context::load_spec;

/// Runs `acoss model`.
pub fn run(args: ModelArgs, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    match args.command {
        ModelCommand::Show { file } => show(&file, out),
    }
}

fn show(spec: &str, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    let lm = load_spec(spec)?;
    let m = &lm.model;
    writeln!(out, "model     {} ({})", m.name, lm.source)?;
    if !m.title.is_empty() {
        writeln!(out, "title     {}", m.title)?;
    }
    if !m.provenance.document.is_empty() {
        writeln!(out, "source    {}", m.provenance.document)?;
    }
    if !m.provenance.tables.is_empty() {
        writeln!(out, "tables    {}", m.provenance.tables.join(", "))?;
    }
    writeln!(out, "ILAS      {}", if m.ilas { "yes (c = b)" } else { "no" })?;
    writeln!(
        out,
        "inputs    {}",
        m.inputs
            .iter()
            .map(|c| format!("{} [{}]", c.name, c.unit))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    writeln!(
        out,
        "outputs   {}",
        m.outputs
            .iter()
            .map(|c| format!("{} [{}, {}]", c.name, c.unit, c.kind.as_str()))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    for g in &m.groups {
        writeln!(out, "group     {}: modes {:?}", g.name, g.modes)?;
    }
    writeln!(out, "{} modes:", m.n_modes())?;
    writeln!(
        out,
        "  {:>4}  {:>10}  {:>7}  {:>11}  {:>11}  {:>11}",
        "id", "ω (rad/s)", "ζ", "|b|", "|c|", "peak (dB)"
    )?;
    for md in &m.modes {
        writeln!(
            out,
            "  {:>4}  {:>10.4}  {:>7.4}  {:>11.4e}  {:>11.4e}  {:>11}{}",
            md.id,
            md.omega_rad_per_s,
            md.zeta,
            md.b_norm(),
            md.c_norm(),
            if md.zeta * md.omega_rad_per_s > 0.0 {
                format!("{:.1}", 20.0 * md.peak_gain().log10())
            } else {
                "—".into()
            },
            if md.isolator { "  isolator" } else { "" }
        )?;
    }
    Ok(())
}
