"""Per-target configuration: templates to render and the context they receive."""
