"""The editor's control panels: FAP sliders, visemes and expressions, muscle tuning."""
