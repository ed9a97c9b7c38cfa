"""Code generation: spec -> joint CSE -> printers -> jinja2 templates -> generated/."""
