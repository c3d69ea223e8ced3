"""Pictures: `scene` draws terrain, threats and paths (paper Figs. 10-11); `convergence` draws cost curves (Figs. 9, 12)."""
