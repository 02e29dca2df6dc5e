"""The deterministic generator of the built-in default head (`python -m muscles.faces.generator`)."""
