"""Learning controllers: the feature vector a learned controller sees (:mod:`.features`),
the genome of the compiled neural-network controller ``mlp`` (:mod:`.genome`), the
environments of :mod:`swarmforage.envs` and evolution (``swarmforage evolve``) build on
them. docs/learning.md says how to use both routes."""
