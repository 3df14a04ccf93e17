"""The local stack: compose.yaml read (``compose``), run as processes and kept up
(``launcher``), started, watched and stopped from the command line (``local``), or turned
into a swarm stack file (``swarm``)."""
