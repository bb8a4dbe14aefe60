//! Loading one Model Exchange FMU: the FMI 2.0 and FMI 3.0 modelDescriptions read into
//! [`MeFmu`]'s value references, states and derivatives, and the instantiation.

use super::{Inner, MeFmu};
use crate::fmi_version::FmiVersion;
use crate::master::Recorder;
use anyhow::{anyhow, bail, Result};
use fmi_rs::fmi2::builder::FMU2Builder;
use fmi_rs::fmi2::{FMU2, ME};
use fmi_rs::fmi3::builder::FMU3Builder;
use fmi_rs::fmi3::FMU3;
use fmi_rs::model_description::fmi2::VariableType;
use std::path::Path;
use std::sync::Arc;

impl MeFmu {
    pub(super) fn load2(path: &Path, instance: &str) -> Result<MeFmu> {
        let b = FMU2Builder::new(&path).map_err(|e| anyhow!("{}: cannot load: {e}", path.display()))?;
        let md = &b.model_description;
        let me = md
            .modelExchange
            .as_ref()
            .ok_or_else(|| anyhow!("{}: no ModelExchange interface in its modelDescription.xml", path.display()))?;
        let id = me.modelIdentifier.clone();
        let var_at = |index: u32| {
            (index as usize).checked_sub(1).and_then(|i| md.modelVariables.get(i)).ok_or_else(|| {
                anyhow!("{id}: ModelStructure names variable index {index}, not in ModelVariables (1-based)")
            })
        };
        let mut state_vrs = Vec::new();
        let mut derivative_vrs = Vec::new();
        for d in &md.derivatives {
            let dv = var_at(d.index)?;
            let VariableType::Real { derivative: Some(s), .. } = &dv.variableType else {
                bail!("{id}: `{}` is listed in <Derivatives> but has no `derivative` attribute", dv.name);
            };
            derivative_vrs.push(dv.valueReference);
            state_vrs.push(var_at(*s)?.valueReference);
        }
        let log = Arc::new(Recorder::default());
        let fmu = FMU2::<ME>::new(
            b.unzipdir.path(),
            &id,
            instance,
            &md.guid,
            false,
            false,
            false,
            log.clone(),
            !me.canNotUseMemoryManagementFunctions,
        )
        .map_err(|e| anyhow!("{id}: fmi2Instantiate (ModelExchange) failed: {e} {}", log.text()))?;
        let vars = md
            .modelVariables
            .iter()
            .map(|v| {
                (v.name.clone(), (v.valueReference, v.causality, matches!(v.variableType, VariableType::Real { .. })))
            })
            .collect();
        let (dd, gs, cs, n_ei) = (
            me.providesDirectionalDerivative,
            me.canGetAndSetFMUstate,
            !me.completedIntegratorStepNotNeeded,
            md.numberOfEventIndicators as usize,
        );
        let mut m = MeFmu::new(id, FmiVersion::V2, log, Inner::V2(fmu, b));
        (m.vars, m.state_vrs, m.derivative_vrs) = (vars, state_vrs, derivative_vrs);
        (m.provides_directional_derivative, m.can_get_and_set_state, m.completed_step_needed) = (dd, gs, cs);
        m.n_event_indicators = n_ei;
        Ok(m)
    }

    pub(super) fn load3(path: &Path, instance: &str) -> Result<MeFmu> {
        use fmi_rs::model_description::fmi3::VariableType as T3;
        let b = FMU3Builder::new(&path).map_err(|e| anyhow!("{}: cannot load: {e}", path.display()))?;
        let md = &b.model_description;
        let me = md
            .modelExchange
            .as_ref()
            .ok_or_else(|| anyhow!("{}: no ModelExchange interface in its modelDescription.xml", path.display()))?;
        let id = me.modelIdentifier.clone();
        let by_vr = |vr: u32| {
            md.modelVariables
                .iter()
                .find(|v| v.valueReference == vr)
                .ok_or_else(|| anyhow!("{id}: ModelStructure names value reference {vr}, not in ModelVariables"))
        };
        let mut state_vrs = Vec::new();
        let mut derivative_vrs = Vec::new();
        for d in &md.derivatives {
            let dv = by_vr(d.valueReference)?;
            let T3::Float64 { derivative: Some(s), .. } = &dv.variableType else {
                bail!("{id}: `{}` is a <ContinuousStateDerivative> but has no `derivative` attribute", dv.name);
            };
            derivative_vrs.push(dv.valueReference);
            state_vrs.push(by_vr(*s)?.valueReference);
        }
        let (lib, resources) = crate::master::fmi3_library(b.unzipdir.path(), &id)?;
        let log = Arc::new(Recorder::default());
        let fmu = FMU3::instantiateModelExchange(
            lib,
            resources.as_deref(),
            instance,
            &md.instantiationToken,
            false,
            false,
            log.clone(),
            false,
        )
        .map_err(|e| anyhow!("{id}: fmi3InstantiateModelExchange failed: {e} {}", log.text()))?;
        let vars = md
            .modelVariables
            .iter()
            .map(|v| {
                let c = crate::master::causality3(v.causality);
                (v.name.clone(), (v.valueReference, c, matches!(v.variableType, T3::Float64 { .. })))
            })
            .collect();
        let (dd, gs, cs, n_ei) = (
            me.providesDirectionalDerivatives,
            me.canGetAndSetFMUState,
            me.needsCompletedIntegratorStep,
            md.eventIndicators.len(),
        );
        let elements = crate::master::elements3(md);
        let mut m = MeFmu::new(id, FmiVersion::V3, log, Inner::V3(fmu, b));
        m.elements = elements;
        (m.vars, m.state_vrs, m.derivative_vrs) = (vars, state_vrs, derivative_vrs);
        (m.provides_directional_derivative, m.can_get_and_set_state, m.completed_step_needed) = (dd, gs, cs);
        m.n_event_indicators = n_ei;
        Ok(m)
    }
}
