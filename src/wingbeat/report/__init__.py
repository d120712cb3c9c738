"""The paper reproduction (`wingbeat reproduce`) and its report, one module per report section."""
