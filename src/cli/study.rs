//! `runup study`: a base scene over a grid of settings, scored against a reference case.

use anyhow::Result;
use clap::Args;
use runup::study;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `runup study`.
#[derive(Args)]
pub struct StudyArgs {
    /// Study file (TOML; see configs/studies/).
    pub study: PathBuf,
    /// Output folder (default: out/study-NAME, NAME the study file's stem).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `runup study`: runs the study (resuming one begun in the same folder) and prints its orders
/// of convergence.
pub fn main(args: StudyArgs) -> Result<()> {
    let StudyArgs { study: path, out } = args;
    let st = study::Study::load(&path)?;
    let out = out.unwrap_or_else(|| {
        let stem = path
            .file_stem()
            .map_or("study".into(), |s| s.to_string_lossy());
        PathBuf::from("out").join(format!("study-{stem}"))
    });
    eprintln!(
        "{}: {} runs ({}), output in {}",
        st.name,
        st.runs.len(),
        st.reference.metric_names().join(", "),
        out.display()
    );
    let o = study::run(
        &st,
        &study::Options {
            out: out.clone(),
            progress: std::io::stderr().is_terminal(),
        },
    )?;
    for f in o.fits.iter().filter(|f| f.order.is_some()) {
        let ord = f.order.expect("filtered");
        println!(
            "{} ({}): observed order {:.2} over {} spacings (r² {:.2})",
            f.metric, f.label, ord.order, ord.points, ord.r2
        );
    }
    println!(
        "done: {} runs made, {} found in study.csv; outputs: {d}/study.csv {d}/study.md \
         {d}/error_vs_wall.png {d}/error_vs_dp.png",
        o.ran,
        o.reused,
        d = out.display()
    );
    Ok(())
}
