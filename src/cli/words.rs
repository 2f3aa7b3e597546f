//! Errors in the command line's words. The library names an option by its field
//! (`lambda`, `latent_rounds`, `algorithm`); here it becomes the flag that sets it
//! (`--lambda`, `--latent-rounds`, `--algo`), so a user is told what to type.

use mmp::learn::LearnError;
use mmp::nav::demo::DemoError;
use mmp::nav::interactive::InteractiveError;
use mmp::nav::GenerateError;
use mmp::objectworld::BenchError;
use mmp::resources::RequestError;
use mmp::synth::SynthError;
use mmp::train::{Advice, TrainError};
use std::error::Error;

/// The flag that sets the library option `name`.
pub fn flag(name: &str) -> String {
    match name {
        "algorithm" => "--algo".to_string(),
        n => format!("--{}", n.replace('_', "-")),
    }
}

/// `--option value: message`, the form of every refused setting.
fn setting(option: &str, value: &str, message: &str) -> String {
    format!("{} {value}: {message}", flag(option))
}

fn request(r: &RequestError) -> String {
    setting(r.option, &r.value, &r.message)
}

fn learn(e: &LearnError) -> Option<String> {
    match e {
        LearnError::Param { name, message } => Some(format!("{} {message}", flag(name))),
        _ => None,
    }
}

/// One error of a chain, in flags where it names an option; `None`: its own text.
fn render_one(e: &(dyn Error + 'static)) -> Option<String> {
    if let Some(t) = e.downcast_ref::<TrainError>() {
        return match t {
            TrainError::Config { option, message } => Some(format!("{} {message}", flag(option))),
            TrainError::Learn(l) => learn(l),
            _ => None,
        };
    }
    if let Some(l) = e.downcast_ref::<LearnError>() {
        return learn(l);
    }
    if let Some(r) = e.downcast_ref::<RequestError>() {
        return Some(request(r));
    }
    if let Some(s) = e.downcast_ref::<SynthError>() {
        return match s {
            SynthError::Setting {
                option,
                value,
                message,
            } => Some(setting(option, value, message)),
            SynthError::Request(r) => Some(request(r)),
            _ => None,
        };
    }
    if let Some(GenerateError::Request(r)) = e.downcast_ref::<GenerateError>() {
        return Some(request(r));
    }
    if let Some(d) = e.downcast_ref::<DemoError>() {
        return match d {
            DemoError::Generate(g) => render_one(g),
            DemoError::Train(t) => render_one(t),
            _ => None,
        };
    }
    if let Some(i) = e.downcast_ref::<InteractiveError>() {
        return match i {
            InteractiveError::Setting {
                option,
                value,
                message,
            } => Some(setting(option, value, message)),
            InteractiveError::Train(t) => render_one(t),
            _ => None,
        };
    }
    if let Some(b) = e.downcast_ref::<BenchError>() {
        return match b {
            BenchError::Config {
                option,
                value,
                message,
            } => Some(setting(option, value, message)),
            BenchError::Request(r) => Some(request(r)),
            BenchError::Learn(l) => learn(l),
            _ => None,
        };
    }
    None
}

/// Advice before or after a run, naming flags where the library names options.
pub fn advice(a: &Advice) -> String {
    match a {
        Advice::TruncatedDemos {
            example,
            steps,
            tail,
        } => format!(
            "example {example}: the demonstrations stop after at most {steps} steps without \
             reaching a terminal, but the discount gives the later steps {:.0}% of the flow, so \
             the expert's visitation is under-counted; pass --horizon {steps} to train on the \
             {steps}-step time-unrolled MDP",
            100.0 * tail
        ),
        Advice::LargeQp { variables } => format!(
            "the QP has about {variables} variables (one per state of every example) and may \
             take minutes and gigabytes; --algo bundle reaches the same optimum, with a \
             certified gap, in seconds (Ctrl-C stops the solve)"
        ),
        Advice::PolicyDisagrees {
            example,
            agreement,
            selected,
        } => format!(
            "example {example}: only {:.1}% of the demonstrated actions are optimal under the \
             learned reward, so the model disagrees with most of the demonstrations; {}",
            100.0 * agreement,
            if *selected {
                "λ was already chosen by cross-validation: try --loss action, other features, \
                 or --algo maxent"
            } else {
                "try --select, a smaller --lambda, or --loss action"
            }
        ),
        other => other.to_string(),
    }
}

/// An error and its causes as `anyhow`'s `{:#}` prints them (joined by ": "), with every
/// option the library names by field shown as its flag.
pub fn render(e: &anyhow::Error) -> String {
    e.chain()
        .map(|c| render_one(c).unwrap_or_else(|| c.to_string()))
        .collect::<Vec<_>>()
        .join(": ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_become_flags_and_other_errors_keep_their_text() {
        assert_eq!(flag("algorithm"), "--algo");
        assert_eq!(flag("latent_rounds"), "--latent-rounds");
        assert_eq!(flag("lambda"), "--lambda");
        let e = anyhow::Error::new(TrainError::Config {
            option: "select_lambdas",
            message: "λ = -1 must be finite and > 0".into(),
        })
        .context("bad options");
        assert_eq!(
            render(&e),
            "bad options: --select-lambdas λ = -1 must be finite and > 0"
        );
        let plain = anyhow::anyhow!("x.json: not found").context("reading");
        assert_eq!(render(&plain), format!("{plain:#}"));
    }
}
