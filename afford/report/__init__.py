"""``afford report``: the thesis's tables and figures regenerated (``build``), one module per
part of the thesis: the affordances' setting and provenance (``extras``), the verb concepts
(``verbs``), the adjectives and nouns (``words``), the tool pushes of 5.1 (``tool_use``);
``html``: the tables' markup."""
