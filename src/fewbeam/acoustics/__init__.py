"""acoustics (under construction in this session)."""
