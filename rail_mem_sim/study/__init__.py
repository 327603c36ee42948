"""Studies: run validated configurations through the model (:mod:`.runner`), read recorded
runs back from bags (:mod:`.recorded`), both into one typed :class:`.record.RunRecord`."""
