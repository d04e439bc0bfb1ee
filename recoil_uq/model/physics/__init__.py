"""Pure vectorised physics of the recoil model, one module per phenomenon (numpy only)."""
