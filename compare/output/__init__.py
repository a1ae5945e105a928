"""What a person reads or views: the Rerun recording (:mod:`.recording`), the reports
(:mod:`.report`), static figures (:mod:`.plots`) and the reproduction of the paper's
figures (:mod:`.reproduction`)."""
