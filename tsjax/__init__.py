"""tsjax: a differentiable simulator of the petrographic polarising microscope."""
