"""The paper's scenarios: scenario runs through the FMU, metrics, findings, figures, report."""
