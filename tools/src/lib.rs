//! The `lvfmu` command line: its arguments ([`args`], clap types that stop here, each converted
//! into a library's plain configuration) and its commands ([`commands`], [`design_cmd`],
//! [`simulate_cmd`], [`list`]: options resolved, a library called, the outcome printed). The work
//! is done by lv-cosim (tools/cosim), lv-studies (tools/studies) and lv-package
//! (tools/package); `src/main.rs` is the command tree.

pub mod args;
pub mod commands;
pub mod design_cmd;
pub mod list;
pub mod simulate_cmd;
