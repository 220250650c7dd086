# constant learning rate
{}
