"""``afford report``: the thesis's tables and figures regenerated (``build``), one module per
part of the thesis or of the page: the affordances' setting (``setting``), the verb concepts
(``verbs``), the adjectives and nouns (``words``), the tool pushes of 5.1 (``tool_use``), a
Kinect frame (``kinect``), the benchmarks' sections (``benchmarks``), the provenance
(``provenance``), the page's CSV files and image check (``page``); ``inputs``: the data
files read, as Structs; ``html``: the tables' markup."""
