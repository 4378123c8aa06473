//! `acoss model show FILE`: validate a model and print its channels and modes;
//! `acoss model synthetic`: write a seeded synthetic model.

use crate::cli::{ModelArgs, ModelCommand, SyntheticArgs};
use crate::context::load_spec;
use crate::error::bad_input;
use acoss_analyses::fmt::short;
use acoss_analyses::synthetic::{SyntheticSpec, modal_model};

/// Runs `acoss model`.
pub fn run(args: ModelArgs, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    match args.command {
        ModelCommand::Show { file } => show(&file, out),
        ModelCommand::Synthetic(a) => synthetic(&a, out),
        ModelCommand::Import(a) => super::files::import(&a, out),
    }
}

fn synthetic(a: &SyntheticArgs, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    let (lo, hi) = (a.omega_min, a.omega_max);
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi >= lo && hi <= 1e8) {
        return bad_input(format!(
            "option --omega-min/--omega-max = {}/{}: need 0 < min <= max <= 1e8 rad/s",
            short(lo, 4),
            short(hi, 4)
        ));
    }
    if !(a.zeta.is_finite() && a.zeta > 0.0 && a.zeta < 1.0) {
        return bad_input(format!("option --zeta = {}: need 0 < ζ < 1", short(a.zeta, 4)));
    }
    let mut spec = SyntheticSpec::new(a.modes as usize, a.inputs as usize, a.outputs as usize)
        .seed(a.seed)
        .omega_range(lo, hi);
    spec.zeta = a.zeta;
    let text = modal_model(&spec).to_toml_string();
    match &a.out {
        None => out.write_all(text.as_bytes())?,
        Some(p) => {
            let mut o = acoss_viz::Outputs::new();
            o.add(p.clone(), text.into_bytes());
            o.commit().map_err(crate::error::output_error)?;
        }
    }
    Ok(())
}

fn show(spec: &str, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    // A structure file (schema acoss-structure-modes/1) is shown as one.
    if let Some((s, src)) = crate::context::load_structure(std::path::Path::new(spec))? {
        writeln!(
            out,
            "structure {} ({src}; schema {})",
            s.name,
            acoss_analyses::cases::shapes::SCHEMA
        )?;
        writeln!(
            out,
            "geometry  {} nodes, {} polylines, {} labelled points, {} boxes; extent {} {}",
            s.nodes.len(),
            s.lines.len(),
            s.points.len(),
            s.boxes.len(),
            short(s.extent(), 4),
            s.length_unit
        )?;
        writeln!(out, "{} modes:", s.modes.len())?;
        for (k, m) in s.modes.iter().enumerate() {
            writeln!(out, "  {:>4}  {:>12} Hz  {}", k + 1, short(m.freq_hz, 6), m.label)?;
        }
        writeln!(
            out,
            "(animate with `acoss modes {spec}`; a structure file has no influence coefficients, so the analyses need a modal model)"
        )?;
        return Ok(());
    }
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
