"""A recorded run measured from its bag: report, skill timeline, plots (./bob eval-bag)."""
