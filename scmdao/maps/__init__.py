"""Design-space maps: the model of one map point, its driver, the reader and the plots."""
