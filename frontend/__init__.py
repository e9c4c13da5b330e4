"""The dashboard: its static files (``static/``) and the browser libraries it is served with."""
