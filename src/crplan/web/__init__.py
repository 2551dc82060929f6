"""Interactive views in the browser: a self-contained HTML view and a local web app."""
