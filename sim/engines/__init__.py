"""The physics engines behind ``sim.engine``'s protocols, one room each."""
