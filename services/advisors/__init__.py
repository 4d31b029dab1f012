"""FORR's advisors (IV), one module each.

Each registers itself by name (`registry.register`); the registry finds them all by importing
every module of this package, so adding one is one file and one line of config. The panel
(`panel.Panel`) builds the advisors the config lists, the tier-1 rules in their order and the
tier-3 voters with their weights. The contract is in `base`: `Rule` (tier 1) and `Voter`
(tier 3).
"""
