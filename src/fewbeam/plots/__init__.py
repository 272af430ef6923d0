"""plots (under construction in this session)."""
