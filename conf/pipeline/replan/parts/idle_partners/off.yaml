# @package pipeline.replan
# Every conflict partner is left out of the confirmed paths (the rounds after a returned plan
# still hold them, with the search).
confirm_idle_partners: false
