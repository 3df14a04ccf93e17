"""The affordance service: the experience store and per-behavior effect predictors."""
