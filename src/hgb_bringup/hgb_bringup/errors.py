"""The application layer's errors (ROS-free): their own module, so that the campaign
runner and its report both import it and neither imports the other back."""
from __future__ import annotations

from hgb_core.errors import BringupError


class CampaignError(BringupError):
    """A plan or a bag that cannot be run or analysed; the message names the problem."""
