"""motion (under construction in this session)."""
